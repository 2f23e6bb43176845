"""One FMU of the closed loop: extracted once, instantiated through fmpy's ``FMU2Slave``.

Value references, types and enumeration items come from the FMU's modelDescription.xml
(``fmpy.read_model_description``); nothing here knows a value reference by heart.

The hot loop calls the FMI functions fmpy loaded (``FMU2Slave._functions``) directly with
preallocated ctypes/NumPy buffers: fmpy's convenience ``getReal``/``setReal`` allocate new
arrays on every call, which would dominate a 20 000-step run. Every status is checked here;
anything worse than ``fmi2Warning`` raises :class:`~astsmc_harness.core.errors.FmuCallError`
naming the component, the function, the status, the simulation time and the FMU's last log
messages.

FMI 3.0 FMUs (``dist/fmi3/``) are read too: :func:`elements` shows their arrays element by
element under the FMI 2 names, and :class:`~astsmc_harness.core.fmu3.Fmu3Component` (fmpy's
``FMU3Slave``) runs them with the same interface, so the same master runs either
(:func:`~astsmc_harness.core.closed_loop.open_component` picks the class).
"""

from __future__ import annotations

import atexit
import ctypes
import difflib
import itertools
import re
import shutil
import tempfile
import weakref
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import printLogMessage
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .errors import FmuCallError, ScenarioError
from .values import number

try:  # fmpy's native proxy that formats the variadic log message
    from fmpy.logging import addLoggerProxy
except Exception:  # pragma: no cover - the proxy ships with fmpy's wheels
    addLoggerProxy = None

_c_double_p = ctypes.POINTER(ctypes.c_double)
_c_int_p = ctypes.POINTER(ctypes.c_int)
_ARRAY_RE = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")
_ITEM_RE = re.compile(r"(?<![\w.])(\d+)\s*(?:=|:)?\s*([A-Za-z][A-Za-z0-9_]*)")
_STATUS_LABELS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

#: The FMI functions called straight through fmpy's table of loaded ctypes functions
#: (``FMU2Slave._functions``, private to fmpy; tests/python/test_fmpy_private_api.py checks
#: that a new fmpy still has them).
RAW_FUNCTIONS = (
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2GetInteger",
    "fmi2SetInteger",
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    "fmi2DoStep",
)


# fmpy's logger proxy (it formats the variadic message in C) keeps ONE process-wide pointer to
# the Python logger it forwards to, replaced by every addLoggerProxy call. So the harness
# registers one dispatcher that lives as long as the process and routes each message by the
# componentEnvironment of its instance; messages of instances it does not know (other fmpy
# users in the same process) are printed as fmpy's default logger prints them.
_LOG_SINKS: dict[int, weakref.ref] = {}
_LOG_KEYS = itertools.count(1)


def _dispatch_log(env, instance, status, category, message) -> None:
    ref = _LOG_SINKS.get(env) if env is not None else None
    sink = ref() if ref is not None else None
    if sink is None:
        printLogMessage(env, instance, status, category, message)
        return
    sink._on_log(status, message.decode("utf-8", "replace") if message else "")


_DISPATCH_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_log)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


# Components still open at interpreter exit are closed then, so that their extraction folders
# go even when a caller forgot close() (garbage collection at exit is not guaranteed).
_OPEN: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    for comp in list(_OPEN):
        try:
            comp.close()
        except Exception:
            pass


def _register_log_sink(component) -> int:
    key = next(_LOG_KEYS)
    _LOG_SINKS[key] = weakref.ref(component)
    return key


class ModelInfo:
    """What a modelDescription says about an FMU in a role: variables, types, enumerations.

    Enough to resolve parameter values and to write SSP archives, without instantiating.
    """

    def __init__(self, role: str, fmu_path: str | Path, renames: Mapping[str, str] | None = None):
        self.role = role
        self.path = Path(fmu_path)
        if not self.path.is_file():
            raise FileNotFoundError(
                f"{role}: FMU not found at {self.path} (build them with ./build-fmu.sh, "
                "or name their folder with --fmus DIR or $ASTSMC_DIST)"
            )
        md = read_model_description(str(self.path), validate=False)
        if md.coSimulation is None:
            raise FmuCallError(
                role, md.modelName, "read_model_description", None, None, ["the FMU does not support Co-Simulation"]
            )
        version = str(md.fmiVersion)
        if not version.startswith(("2.", "3.")):
            raise FmuCallError(
                role,
                md.modelName,
                "read_model_description",
                None,
                None,
                [f"FMI {md.fmiVersion} is not supported (FMI 2.0 and 3.0 only)"],
            )
        self.model_description = md
        self.model = md.modelName
        #: 3 for an FMI 3.0 FMU, whose arrays the harness sees element by element (see
        #: :func:`elements`), else 2.
        self.fmi_major = int(version[0])
        #: The harness's name of each variable -> the name in the FMU's modelDescription.xml.
        self.fmu_names: dict[str, str] = {}
        self._order = [(v.name, v) for v in md.modelVariables] if self.fmi_major == 2 else elements(md)
        self.variables = dict(self._order)
        if renames:
            self._rename(renames)

    def _rename(self, renames: Mapping[str, str]) -> None:
        """Give variables another name in the harness (``{"theta[1]": "q[1]"}``; an array
        name renames every element: ``{"theta": "q"}``). Value references are untouched."""
        mapping: dict[str, str] = {}  # FMU name -> harness name
        problems = []
        for old, new in renames.items():
            new = str(new).strip()
            if not new:
                problems.append(f"{old}: empty new name")
            elif old in self.variables:
                mapping[old] = new
            elif f"{old}[1]" in self.variables:
                if array_base(new)[1] is not None:
                    problems.append(f"{old} is an array; map it to an array name ({array_base(new)[0]}), not to {new}")
                    continue
                i = 1
                while f"{old}[{i}]" in self.variables:
                    mapping[f"{old}[{i}]"] = f"{new}[{i}]"
                    i += 1
            else:
                try:
                    self.variable(old)
                except ScenarioError as exc:
                    problems.append(str(exc))
        taken: dict[str, str] = {}
        for name, _ in self._order:
            harness = mapping.get(name, name)
            if harness in taken:
                problems.append(f"{harness!r} would name both {taken[harness]} and {name} of the FMU")
            taken[harness] = name
        if problems:
            raise ScenarioError(f"{self.role} ({self.model}): cannot rename: " + "; ".join(problems))
        self.fmu_names = {new: old for old, new in mapping.items()}
        self._order = [(mapping.get(name, name), v) for name, v in self._order]
        self.variables = dict(self._order)

    def described(self, name: str) -> str:
        """``Plant.q[1]``, or ``Plant.q[1] (the FMU's theta[1])`` for a renamed variable."""
        fmu = self.fmu_names.get(name)
        return f"{self.role}.{name}" + (f" (the FMU's {fmu})" if fmu else "")

    # ----- variables ----------------------------------------------------------------------

    def names(self, causality: str | Iterable[str], types: Iterable[str] = ("Real",)) -> list[str]:
        """Variable names with the given causality (and type), in modelDescription order."""
        caus = {causality} if isinstance(causality, str) else set(causality)
        ts = set(types)
        return [n for n, v in self._order if v.causality in caus and v.type in ts]

    def vr(self, name: str) -> int:
        return self.variable(name).valueReference

    def unit(self, name: str) -> str | None:
        """The unit of variable ``name`` (an array name: of its first element), from its own
        ``unit`` or its declared type's; None for none (a dimensionless gain) or no such name."""
        v = self.variables.get(name) or self.variables.get(f"{name}[1]")
        if v is None:
            return None
        unit = getattr(v, "unit", None) or getattr(getattr(v, "declaredType", None), "unit", None)
        return str(unit) if unit else None

    def variable(self, name: str):
        try:
            return self.variables[name]
        except KeyError:
            # offer array names once (theta, not theta[1], theta[2])
            candidates = sorted({array_base(v)[0] for v in self.variables} | set(self.variables))
            close = difflib.get_close_matches(array_base(name)[0], candidates, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise ScenarioError(f"{self.role} ({self.model}) has no variable {name!r}{hint}") from None

    def expand(self, name: str, value: Any) -> list[tuple[str, Any]]:
        """``theta=[0.1, 0.2]`` → ``[("theta[1]", 0.1), ("theta[2]", 0.2)]``; a scalar for an
        array name goes to every element; a plain name stays as it is."""
        if name in self.variables:
            if isinstance(value, (list, tuple)):
                raise ScenarioError(f"{self.role}.{name} is a scalar; got a list {value!r}")
            return [(name, value)]
        elements = []
        i = 1
        while f"{name}[{i}]" in self.variables:
            elements.append(f"{name}[{i}]")
            i += 1
        if not elements:
            self.variable(name)  # raises with a hint
        if isinstance(value, (list, tuple)):
            if len(value) != len(elements):
                raise ScenarioError(f"{self.role}.{name} has {len(elements)} elements; got {len(value)} values")
            return list(zip(elements, value, strict=True))
        return [(e, value) for e in elements]

    def convert(self, name: str, value: Any):
        """A value of the variable's FMI type (enumeration items by name, numbers from text)."""
        v = self.variable(name)
        where = f"{self.role}.{name}"
        if v.type == "Real":
            return number(value, where)
        if v.type in ("Enumeration", "Integer") and isinstance(value, str) and self.items(name):
            items = self.items(name)
            for item, number_ in items:
                if item.lower() == value.strip().lower():
                    return number_
            try:
                return int(value)
            except ValueError:
                names = ", ".join(f"{it} ({n})" for it, n in items)
                raise ScenarioError(f"{where}: {value!r} is not one of the items: {names}") from None
        if v.type == "Enumeration":
            if isinstance(value, bool) or not float(value).is_integer():
                raise ScenarioError(f"{where}: enumeration value must be an item name or an integer, got {value!r}")
            return int(value)
        if v.type == "Integer":
            if isinstance(value, bool):
                raise ScenarioError(f"{where}: expected an integer, got a boolean")
            x = number(value, where)
            if not x.is_integer():
                raise ScenarioError(f"{where}: expected an integer, got {value!r}")
            return int(x)
        if v.type == "Boolean":
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.lower() in ("true", "false", "1", "0"):
                return value.lower() in ("true", "1")
            if isinstance(value, (int, float)) and value in (0, 1):
                return bool(value)
            raise ScenarioError(f"{where}: expected a boolean, got {value!r}")
        raise ScenarioError(f"{where}: variables of type {v.type} are not supported")

    def items(self, name: str) -> list[tuple[str, int]]:
        """The named values of a selector: the items of an Enumeration, or, for an Integer
        selector, the pairs ``<number> <name>`` listed in its description (e.g. ``"Control
        law: 1 ASTSMC, 2 ASTSMCSC"``; some importers, libcosim among them, ignore FMI 2.0
        enumerations, so a selector may be declared as an Integer)."""
        v = self.variable(name)
        if v.type == "Enumeration" and v.declaredType is not None:
            return [(it.name, int(it.value)) for it in v.declaredType.items]
        if v.type == "Integer" and v.description:
            return [(m.group(2), int(m.group(1))) for m in _ITEM_RE.finditer(v.description)]
        return []

    def enumeration_name(self, name: str, value: int) -> str:
        for item, number_ in self.items(name):
            if number_ == int(value):
                return item
        return str(value)

    def resolve(self, params: dict[str, Any]) -> dict[str, Any]:
        """Expand and convert a ``{name: value}`` table to ``{variable name: FMI value}``."""
        out: dict[str, Any] = {}
        for name, value in params.items():
            for elem, val in self.expand(name, value):
                var = self.variable(elem)
                if var.causality not in ("parameter", "input"):
                    raise ScenarioError(
                        f"{self.role}.{elem} has causality {var.causality}; only parameters and inputs can be set"
                    )
                out[elem] = self.convert(elem, val)
        return out


class Instance(ModelInfo):
    """What the FMI 2.0 and 3.0 components share: the extraction folder, fmpy's slave
    instantiated in it, the FMU's log, the status check, the life-cycle calls both versions
    make alike and the fast buffer calls of the co-simulation loop. A subclass states what its
    FMI version does differently: the fmpy slave class and how to instantiate it, the names of
    the C functions, the raw function table it binds, the trailing arguments of a step, how a
    variable list maps onto value references, and the slow-path value access."""

    #: fmpy's slave class of the FMI version (``FMU2Slave``, ``FMU3Slave``).
    _SLAVE: Any
    #: the prefix of the extraction folder's name.
    _UNZIP_PREFIX: str
    #: the C names used in error messages and to look up the raw functions.
    _INSTANTIATE: str
    _FREE_INSTANCE: str
    _GET_REAL: str
    _SET_REAL: str
    _GET_INTEGER: str
    _DO_STEP: str

    def __init__(
        self,
        role: str,
        fmu_path: str | Path,
        instance_name: str | None = None,
        logging_on: bool = False,
        echo_log: bool = False,
        renames: Mapping[str, str] | None = None,
    ):
        self.unzipdir: Path | None = None
        self.slave: Any = None
        self._instantiated = False
        super().__init__(role, fmu_path, renames)
        self._check_version()
        md = self.model_description
        self.log: deque[str] = deque(maxlen=40)
        self.warnings = 0
        self.echo_log = echo_log
        self.time: float | None = None  # simulation time of the current call, for errors

        self.unzipdir = Path(tempfile.mkdtemp(prefix=f"{self._UNZIP_PREFIX}_{role}_"))
        _OPEN.add(self)
        try:
            extract(str(self.path), unzipdir=str(self.unzipdir))
            self.slave = self._SLAVE(
                guid=md.guid,
                unzipDirectory=str(self.unzipdir),
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=instance_name or role,
            )
            try:
                self._instantiate(logging_on)
            except Exception as exc:
                raise FmuCallError(
                    role, self.model, self._INSTANTIATE, None, None, list(self.log) + [str(exc)]
                ) from None
            self._instantiated = True
            self._c = self.slave.component
            self._fn: Mapping[str, Any] = self._raw_functions()
        except BaseException:
            self.close()
            raise

    # ----- what a version states ------------------------------------------------------------

    def _check_version(self) -> None:
        """Raise when the modelDescription is not of this component's FMI version."""

    def _instantiate(self, logging_on: bool) -> None:
        raise NotImplementedError

    def _raw_functions(self) -> Mapping[str, Any]:
        """The C functions the component calls directly, by name."""
        raise NotImplementedError

    def _step_tail(self) -> tuple:
        """The arguments of the DoStep call after the component, the time and the step size."""
        raise NotImplementedError

    def _buffer_args(self, names: Sequence[str], ptr, what: str, type_: str = "Real") -> tuple:
        """The arguments of a get/set of the variables ``names`` (of type ``type_``, Real or
        Integer) on the buffer at ``ptr`` (``what``: ``reads`` or ``writes``, for the error
        message)."""
        raise NotImplementedError

    # ----- logging and status ---------------------------------------------------------------

    def _on_log(self, status: int, message: str) -> None:
        label = _STATUS_LABELS[status] if 0 <= status < len(_STATUS_LABELS) else str(status)
        text = f"[{label}] {message}"
        self.log.append(text)
        if self.echo_log:
            print(f"{self.role}: {text}")

    def check(self, status: int, function: str) -> None:
        if status == 0:
            return
        if status == 1:
            self.warnings += 1
            return
        raise FmuCallError(self.role, self.model, function, status, self.time, list(self.log))

    def _call(self, function: str, *args) -> None:
        """A life-cycle call through fmpy's wrappers, with the harness's error message."""
        try:
            getattr(self.slave, function)(*args)
        except FmuCallError:
            raise
        except Exception as exc:
            status = getattr(exc, "status", None)
            name = getattr(exc, "function", function)
            raise FmuCallError(
                self.role,
                self.model,
                name,
                status,
                self.time,
                list(self.log) + ([] if status is not None else [str(exc)]),
            ) from None

    # ----- life cycle ---------------------------------------------------------------------

    def exit_initialization(self) -> None:
        self._call("exitInitializationMode")

    def reset(self) -> None:
        """Back to the instantiated state with the FMU's own start values."""
        self.time = None
        self.warnings = 0
        self.log.clear()
        self._call("reset")

    def terminate(self) -> None:
        self._call("terminate")

    def close(self) -> None:
        """Free the instance, unload the library and delete the extracted files."""
        slave, self.slave = self.slave, None
        if slave is not None:
            try:
                if self._instantiated:
                    try:
                        getattr(slave, self._FREE_INSTANCE)(slave.component)
                    except Exception:
                        pass
                slave.freeLibrary()
            except Exception:
                pass
        self._instantiated = False
        key = getattr(self, "_log_key", None)  # None without a log sink, or before its callbacks
        if key is not None:
            _LOG_SINKS.pop(key, None)
        if self.unzipdir is not None:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            self.unzipdir = None

    def __del__(self):  # pragma: no cover - last resort only
        try:
            self.close()
        except Exception:
            pass

    # ----- fast buffer calls (the co-simulation loop) ---------------------------------------

    def _buffer_call(
        self, function: str, names: Sequence[str], buf: np.ndarray, label: str, what: str, type_: str = "Real"
    ):
        dtype, ptr_type = (np.float64, _c_double_p) if type_ == "Real" else (np.int32, _c_int_p)
        if buf.dtype != dtype or not buf.flags.c_contiguous or buf.size != len(names):
            raise ValueError(f"{label} must be a contiguous {np.dtype(dtype).name} array of len(names)")
        args = self._buffer_args(names, buf.ctypes.data_as(ptr_type), what, type_)
        # The raw C function on ``buf`` in place (see _raw_functions): no wrapper call, no array
        # or list made per call; Python's check is reached only on a bad status.
        fn, check = self._fn[function], self.check

        def call():
            status = fn(*args)
            if status:
                check(status, function)

        call.keep = (args, buf)  # type: ignore[attr-defined]  # the buffers live as long as the closure
        return call

    def real_reader(self, names: Sequence[str], out: np.ndarray):
        """A function that fills ``out`` (float64, contiguous) with the Real variables ``names``."""
        return self._buffer_call(self._GET_REAL, names, out, "out", "reads")

    def integer_reader(self, names: Sequence[str], out: np.ndarray):
        """A function that fills ``out`` (int32, contiguous) with the Integer variables ``names``
        (outputs such as a plant's ``at_limit[i]`` and ``limit_contacts``, for the record)."""
        return self._buffer_call(self._GET_INTEGER, names, out, "out", "reads", "Integer")

    def real_writer(self, names: Sequence[str], src: np.ndarray):
        """A function that sets the Real variables ``names`` from ``src`` (float64, contiguous)."""
        return self._buffer_call(self._SET_REAL, names, src, "src", "writes")

    def stepper(self):
        """A function ``step(t, h)`` calling DoStep with status checking."""
        # The raw DoStep: fmpy's wrapper, with its logger test and exception on every step, is
        # skipped; the status is checked here.
        fn, c, check, tail, name = self._fn[self._DO_STEP], self._c, self.check, self._step_tail(), self._DO_STEP

        def step(t: float, h: float):
            status = fn(c, t, h, *tail)
            if status:
                self.time = t
                check(status, name)

        return step


#: The FMI 2 getter and setter of each type, with its C type and the Python type of a value.
_ACCESS: dict[str, tuple[str, str, Any, Any]] = {
    "Real": ("fmi2GetReal", "fmi2SetReal", ctypes.c_double, float),
    "Integer": ("fmi2GetInteger", "fmi2SetInteger", ctypes.c_int, int),
    "Enumeration": ("fmi2GetInteger", "fmi2SetInteger", ctypes.c_int, int),
    "Boolean": ("fmi2GetBoolean", "fmi2SetBoolean", ctypes.c_int, bool),
}


class FmuComponent(Instance):
    """An extracted, instantiated FMU in the role ``role`` (``Trajectory``, ``Controller``, ``Plant``).

    Use :meth:`setup` (fresh or after :meth:`reset`), :meth:`set_values` (parameters, in the
    instantiated state), :meth:`enter_initialization`, :meth:`exit_initialization`, then the
    buffer-based calls of :class:`~astsmc_harness.core.closed_loop.ClosedLoop`. :meth:`close` frees the
    instance and deletes the extraction folder (also on garbage collection, as a last resort).
    """

    _SLAVE = FMU2Slave
    _UNZIP_PREFIX = "astsmc"
    _INSTANTIATE = "fmi2Instantiate"
    _FREE_INSTANCE = "fmi2FreeInstance"
    _GET_REAL = "fmi2GetReal"
    _SET_REAL = "fmi2SetReal"
    _GET_INTEGER = "fmi2GetInteger"
    _DO_STEP = "fmi2DoStep"

    def _instantiate(self, logging_on: bool) -> None:
        self._callbacks = self._make_callbacks()
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=logging_on)

    def _raw_functions(self) -> Mapping[str, Any]:
        # fmpy's private table of the library's functions, as ctypes function pointers with
        # the C signature declared. Its wrappers (fmi2DoStep, getReal, ...) go through
        # fmpy's _call on every call (table lookup, call-logger test, status check raising
        # its own exception) and getReal/setReal also build new ctypes arrays and a Python
        # list; called directly, a step costs the C call alone, on buffers made once, and
        # check() turns the status into the harness's error. `component` is the fmi2Component.
        return {name: self.slave._functions[name] for name in RAW_FUNCTIONS}

    def _step_tail(self) -> tuple:
        return (1,)  # noSetFMUStatePriorToCurrentPoint

    def _buffer_args(self, names: Sequence[str], ptr, what: str, type_: str = "Real") -> tuple:
        n = len(names)
        return (self._c, (ctypes.c_uint * n)(*[self.vr(x) for x in names]), n, ptr)

    # ----- logging ------------------------------------------------------------------------

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        self._log_key = _register_log_sink(self)
        cb = fmi2CallbackFunctions()
        cb.logger = _DISPATCH_LOGGER
        cb.allocateMemory = _ALLOCATE
        cb.freeMemory = _FREE
        cb.componentEnvironment = self._log_key  # how the dispatcher finds this component
        if addLoggerProxy is not None:
            addLoggerProxy(ctypes.byref(cb))
        return cb

    # ----- life cycle ---------------------------------------------------------------------

    def setup(self, start: float, stop: float | None) -> None:
        self.time = None
        self._call("setupExperiment", None, start, stop)

    def enter_initialization(self) -> None:
        self._call("enterInitializationMode")

    # ----- values (slow path: parameters and checks) ----------------------------------------

    def set_values(self, values: dict[str, Any]) -> None:
        """Set already-resolved values (see :meth:`resolve`), grouped by type."""
        # One raw call per C function (fmpy's private function table, see _raw_functions): no
        # per-call wrapper, and the harness's status check and error message. Reals first,
        # then Integers and Enumerations, then Booleans.
        groups: dict[str, tuple[Any, list[tuple[int, Any]]]] = {s: (ct, []) for _, s, ct, _ in _ACCESS.values()}
        for name, val in values.items():
            v = self.variables[name]
            if v.type in _ACCESS:
                _, set_, _, kind = _ACCESS[v.type]
                groups[set_][1].append((v.valueReference, int(kind(val)) if kind is bool else kind(val)))
        for set_, (ctype, pairs) in groups.items():
            if pairs:
                vr = (ctypes.c_uint * len(pairs))(*[r for r, _ in pairs])
                val = (ctype * len(pairs))(*[x for _, x in pairs])
                self.check(self._fn[set_](self._c, vr, len(pairs), val), set_)

    def get_values(self, names: Sequence[str]) -> dict[str, Any]:
        """Read variables of any supported type (slow path: for parameters and checks)."""
        # The raw calls as set_values, so that a failed read is reported as the harness does.
        out = {}
        for name in names:
            v = self.variable(name)
            if v.type in _ACCESS:
                get, _, ctype, kind = _ACCESS[v.type]
                vr = (ctypes.c_uint * 1)(v.valueReference)
                value = (ctype * 1)()
                self.check(self._fn[get](self._c, vr, 1, value), get)
                out[name] = kind(value[0])
        return out


#: The FMI 2 type names the harness speaks, for FMI 3 types.
_FMI2_TYPE = {
    "Float64": "Real",
    "Float32": "Real",
    "Int32": "Integer",
    "Enumeration": "Enumeration",
    "Boolean": "Boolean",
}


class Element:
    """One value of an FMI 3.0 variable, as the harness sees it: an array ``q`` of two values is
    ``q[1]`` and ``q[2]`` (the FMI 2 names of the same values), both at the array's value
    reference, at positions ``index`` 0 and 1; a scalar is itself at index 0. ``type`` is the
    FMI 2 name (``Real`` for Float64, ``Integer`` for Int32), ``fmi3_type`` the FMI 3 one."""

    def __init__(self, v, name: str, index: int, size: int, start):
        self.variable = v
        self.name = name
        self.valueReference = v.valueReference
        self.index = index
        self.size = size
        self.causality = v.causality
        self.variability = v.variability
        self.initial = v.initial
        self.description = v.description
        self.declaredType = v.declaredType
        self.fmi3_type = v.type
        self.type = _FMI2_TYPE.get(v.type, v.type)
        self.start = start
        self.clocks = getattr(v, "clocks", None)
        self.unit = v.unit if v.unit is not None else getattr(v.declaredType, "unit", None)

    def __repr__(self) -> str:
        return f"Element({self.name!r}, vr={self.valueReference}, index={self.index})"


def elements(md) -> list[tuple[str, Element]]:
    """The values of an FMI 3.0 modelDescription's variables, by their FMI 2 names (``q[1]``
    ... for an array ``q``), in order; the independent variable and clocks are not values the
    harness connects or sets, and are left out."""
    out = []
    for v in md.modelVariables:
        if v.type == "Clock" or v.causality == "independent":
            continue
        shape = tuple(getattr(v, "shape", ()) or ())
        size = 1
        for n in shape:
            size *= int(n)
        starts = v.start.split() if isinstance(v.start, str) else ([v.start] if v.start is not None else [])
        if not shape:
            out.append((v.name, Element(v, v.name, 0, 1, v.start)))
            continue
        if len(shape) != 1:
            raise ScenarioError(f"{v.name}: arrays of {len(shape)} dimensions are not supported")
        for i in range(size):
            start = starts[i] if len(starts) == size else (starts[0] if starts else None)
            name = f"{v.name}[{i + 1}]"
            out.append((name, Element(v, name, i, size, start)))
    return out


def array_base(name: str) -> tuple[str, int | None]:
    """``"tau[2]"`` → ``("tau", 2)``; ``"L"`` → ``("L", None)``."""
    m = _ARRAY_RE.match(name)
    return (m.group("base"), int(m.group("index"))) if m else (name, None)
