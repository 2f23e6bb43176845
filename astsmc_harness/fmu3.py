"""One FMI 3.0 FMU of the closed loop: extracted once, instantiated through fmpy's ``FMU3Slave``.

The same interface as :class:`~astsmc_harness.fmu.FmuComponent` (FMI 2.0), so that
:class:`~astsmc_harness.system.ClosedLoop` runs either: the variables are the values of the FMI 3
variables by their FMI 2 names (``q[1]``, ``q[2]`` for the array ``q``, see
:func:`~astsmc_harness.fmu.elements`), and the calls read and write the arrays whole, as FMI 3
does. The instance is made without event mode (``eventModeUsed = False``): the controller then
samples by itself at its sample period, every sample instant inside a step taken with the
inputs held, as the FMI 2.0 controller does; its sample clock is not activated. The hot loop
calls the functions fmpy loaded with preallocated buffers, as the FMI 2.0 component does.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from collections import deque
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract
from fmpy.fmi3 import FMU3Slave

from .errors import FmuCallError, ScenarioError
from .fmu import _OPEN, _STATUS_LABELS, ModelInfo

_c_double_p = ctypes.POINTER(ctypes.c_double)

#: The FMI 3 getter and setter of each FMI 2 type name, with its C type.
_ACCESS: dict[str, tuple[str, str, Any]] = {
    "Real": ("fmi3GetFloat64", "fmi3SetFloat64", ctypes.c_double),
    "Integer": ("fmi3GetInt32", "fmi3SetInt32", ctypes.c_int32),
    "Enumeration": ("fmi3GetInt64", "fmi3SetInt64", ctypes.c_int64),
    "Boolean": ("fmi3GetBoolean", "fmi3SetBoolean", ctypes.c_bool),
}


class Fmu3Component(ModelInfo):
    """An extracted, instantiated FMI 3.0 FMU in the role ``role``; see
    :class:`~astsmc_harness.fmu.FmuComponent` for the life cycle. :meth:`setup` keeps the
    experiment's times for :meth:`enter_initialization` (``fmi3EnterInitializationMode`` takes
    them)."""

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
        self.slave: FMU3Slave | None = None
        self._instantiated = False
        super().__init__(role, fmu_path, renames)
        if self.fmi_major != 3:
            raise FmuCallError(
                role, self.model, "read_model_description", None, None, [f"{self.path} is not an FMI 3.0 FMU"]
            )
        md = self.model_description
        self.log: deque[str] = deque(maxlen=40)
        self.warnings = 0
        self.echo_log = echo_log
        self.time: float | None = None
        self._experiment: tuple[float, float | None] = (0.0, None)
        self.unzipdir = Path(tempfile.mkdtemp(prefix=f"astsmc3_{role}_"))
        _OPEN.add(self)
        try:
            extract(str(self.path), unzipdir=str(self.unzipdir))
            self.slave = FMU3Slave(
                guid=md.guid,
                unzipDirectory=str(self.unzipdir),
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=instance_name or role,
            )

            def on_log(env, status, category, message):
                self._on_log(status, message.decode("utf-8", "replace") if message else "")

            self._on_log_c = on_log  # kept alive with the component
            try:
                self.slave.instantiate(loggingOn=logging_on, eventModeUsed=False, logMessage=on_log)
            except Exception as exc:
                raise FmuCallError(
                    role, self.model, "fmi3InstantiateCoSimulation", None, None, list(self.log) + [str(exc)]
                ) from None
            self._instantiated = True
            fn = self.slave._functions
            self._c = self.slave.component
            self._fn = fn
            self._do_step = fn["fmi3DoStep"]
            self._step_out = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        except BaseException:
            self.close()
            raise

    # ----- logging and status ----------------------------------------------------------------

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

    # ----- life cycle -------------------------------------------------------------------------

    def setup(self, start: float, stop: float | None) -> None:
        self.time = None
        self._experiment = (start, stop)

    def enter_initialization(self) -> None:
        start, stop = self._experiment
        self._call("enterInitializationMode", None, start, stop)

    def exit_initialization(self) -> None:
        self._call("exitInitializationMode")

    def reset(self) -> None:
        self.time = None
        self.warnings = 0
        self.log.clear()
        self._call("reset")

    def terminate(self) -> None:
        self._call("terminate")

    def close(self) -> None:
        slave, self.slave = self.slave, None
        if slave is not None:
            try:
                if self._instantiated:
                    try:
                        slave.fmi3FreeInstance(slave.component)
                    except Exception:
                        pass
                slave.freeLibrary()
            except Exception:
                pass
        self._instantiated = False
        if self.unzipdir is not None:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            self.unzipdir = None

    def __del__(self):  # pragma: no cover - last resort only
        try:
            self.close()
        except Exception:
            pass

    # ----- values (slow path: parameters and checks) ----------------------------------------

    def _read(self, vr: int, ty: str, size: int) -> list:
        get, _, ctype = _ACCESS[ty]
        vrs = (ctypes.c_uint32 * 1)(vr)
        val = (ctype * size)()
        self.check(self._fn[get](self._c, vrs, 1, val, size), get)
        return list(val)

    def _write(self, vr: int, ty: str, values: Sequence) -> None:
        _, set_, ctype = _ACCESS[ty]
        vrs = (ctypes.c_uint32 * 1)(vr)
        val = (ctype * len(values))(*values)
        self.check(self._fn[set_](self._c, vrs, 1, val, len(values)), set_)

    def _arrays(self, names) -> dict[int, tuple[Any, list[tuple[int, str]]]]:
        """The variables behind element ``names``: value reference -> (an element, [(index, name)])."""
        out: dict[int, tuple[Any, list[tuple[int, str]]]] = {}
        for name in names:
            e = self.variables[name]
            out.setdefault(e.valueReference, (e, []))[1].append((e.index, name))
        return out

    def set_values(self, values: dict[str, Any]) -> None:
        """Set already-resolved values (see :meth:`resolve`); an array of which only some
        elements are given is read first, so that the others keep their values."""
        for vr, (e, members) in self._arrays(values).items():
            if e.type not in _ACCESS:
                continue
            full = self._read(vr, e.type, e.size) if len(members) < e.size else [0] * e.size
            for index, name in members:
                v = values[name]
                full[index] = float(v) if e.type == "Real" else (bool(v) if e.type == "Boolean" else int(v))
            self._write(vr, e.type, full)

    def get_values(self, names: Sequence[str]) -> dict[str, Any]:
        out = {}
        for n in names:
            self.variable(n)  # raises with a hint for an unknown name
        for vr, (e, members) in self._arrays(names).items():
            if e.type not in _ACCESS:
                continue
            full = self._read(vr, e.type, e.size)
            for index, name in members:
                x = full[index]
                out[name] = float(x) if e.type == "Real" else (bool(x) if e.type == "Boolean" else int(x))
        return out

    # ----- fast buffer calls (the co-simulation loop) ------------------------------------------

    def _whole_arrays(self, names: Sequence[str], what: str) -> list[int]:
        """The value references of ``names`` when they are whole arrays (and scalars), each
        with its elements in order; FMI 3 reads and writes an array only whole."""
        vrs, i = [], 0
        while i < len(names):
            e = self.variables[names[i]]
            if e.type != "Real":
                raise ScenarioError(f"{self.described(names[i])}: only Real values are exchanged")
            run = [self.variables[n] for n in names[i : i + e.size]]
            if (
                e.index != 0
                or len(run) < e.size
                or any(r.valueReference != e.valueReference or r.index != k for k, r in enumerate(run))
            ):
                raise ScenarioError(
                    f"{self.role} ({self.model}): {what} {names[i]} alone; an FMI 3.0 FMU reads and writes "
                    f"the array {e.variable.name} whole: connect all its {e.size} elements, in order"
                )
            vrs.append(e.valueReference)
            i += e.size
        return vrs

    def real_reader(self, names: Sequence[str], out: np.ndarray):
        if out.dtype != np.float64 or not out.flags.c_contiguous or out.size != len(names):
            raise ValueError("out must be a contiguous float64 array of len(names)")
        vrs = self._whole_arrays(names, "reads")
        vr = (ctypes.c_uint32 * len(vrs))(*vrs)
        n_vr, n = len(vrs), len(names)
        ptr = out.ctypes.data_as(_c_double_p)
        fn, c, check = self._fn["fmi3GetFloat64"], self._c, self.check

        def read():
            status = fn(c, vr, n_vr, ptr, n)
            if status:
                check(status, "fmi3GetFloat64")

        read.keep = (vr, out)  # type: ignore[attr-defined]  # the buffers live as long as the closure
        return read

    def real_writer(self, names: Sequence[str], src: np.ndarray):
        if src.dtype != np.float64 or not src.flags.c_contiguous or src.size != len(names):
            raise ValueError("src must be a contiguous float64 array of len(names)")
        vrs = self._whole_arrays(names, "writes")
        vr = (ctypes.c_uint32 * len(vrs))(*vrs)
        n_vr, n = len(vrs), len(names)
        ptr = src.ctypes.data_as(_c_double_p)
        fn, c, check = self._fn["fmi3SetFloat64"], self._c, self.check

        def write():
            status = fn(c, vr, n_vr, ptr, n)
            if status:
                check(status, "fmi3SetFloat64")

        write.keep = (vr, src)  # type: ignore[attr-defined]  # the buffers live as long as the closure
        return write

    def stepper(self):
        """A function ``step(t, h)`` calling fmi3DoStep with status checking."""
        fn, c, check = self._do_step, self._c, self.check
        ev, term, early, last = self._step_out
        refs = (ctypes.byref(ev), ctypes.byref(term), ctypes.byref(early), ctypes.byref(last))

        def step(t: float, h: float):
            status = fn(c, t, h, True, *refs)
            if status:
                self.time = t
                check(status, "fmi3DoStep")

        return step
