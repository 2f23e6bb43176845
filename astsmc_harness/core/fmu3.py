"""One FMI 3.0 FMU of the closed loop: extracted once, instantiated through fmpy's ``FMU3Slave``.

The same interface as :class:`~astsmc_harness.core.fmu.FmuComponent` (FMI 2.0), so that
:class:`~astsmc_harness.core.closed_loop.ClosedLoop` runs either: the variables are the values of the FMI 3
variables by their FMI 2 names (``q[1]``, ``q[2]`` for the array ``q``, see
:func:`~astsmc_harness.core.fmu.elements`), and the calls read and write the arrays whole, as FMI 3
does. The instance is made without event mode (``eventModeUsed = False``): the controller then
samples by itself at its sample period, every sample instant inside a step taken with the
inputs held, as the FMI 2.0 controller does; its sample clock is not activated. The hot loop
calls the functions fmpy loaded with preallocated buffers, as the FMI 2.0 component does.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping, Sequence
from typing import Any

from fmpy.fmi3 import FMU3Slave

from .errors import FmuCallError, ScenarioError
from .fmu import Instance

#: The FMI 3 getter and setter of each FMI 2 type name, with its C type.
_ACCESS: dict[str, tuple[str, str, Any]] = {
    "Real": ("fmi3GetFloat64", "fmi3SetFloat64", ctypes.c_double),
    "Integer": ("fmi3GetInt32", "fmi3SetInt32", ctypes.c_int32),
    "Enumeration": ("fmi3GetInt64", "fmi3SetInt64", ctypes.c_int64),
    "Boolean": ("fmi3GetBoolean", "fmi3SetBoolean", ctypes.c_bool),
}


class Fmu3Component(Instance):
    """An extracted, instantiated FMI 3.0 FMU in the role ``role``; see
    :class:`~astsmc_harness.core.fmu.FmuComponent` for the life cycle. :meth:`setup` keeps the
    experiment's times for :meth:`enter_initialization` (``fmi3EnterInitializationMode`` takes
    them)."""

    _SLAVE = FMU3Slave
    _UNZIP_PREFIX = "astsmc3"
    _INSTANTIATE = "fmi3InstantiateCoSimulation"
    _FREE_INSTANCE = "fmi3FreeInstance"
    _GET_REAL = "fmi3GetFloat64"
    _SET_REAL = "fmi3SetFloat64"
    _GET_INTEGER = "fmi3GetInt32"
    _DO_STEP = "fmi3DoStep"

    #: the start and stop time :meth:`setup` was given.
    _experiment: tuple[float, float | None] = (0.0, None)

    def _check_version(self) -> None:
        if self.fmi_major != 3:
            raise FmuCallError(
                self.role,
                self.model,
                "read_model_description",
                None,
                None,
                [f"{self.path} is not an FMI 3.0 FMU"],
            )

    def _instantiate(self, logging_on: bool) -> None:
        def on_log(env, status, category, message):
            self._on_log(status, message.decode("utf-8", "replace") if message else "")

        self._on_log_c = on_log  # kept alive with the component
        self.slave.instantiate(loggingOn=logging_on, eventModeUsed=False, logMessage=on_log)

    def _raw_functions(self) -> Mapping[str, Any]:
        # fmpy's private table of loaded functions, as the FMI 2.0 component uses it (see there).
        return self.slave._functions

    def _step_tail(self) -> tuple:
        # noSetFMUStatePriorToCurrentPoint, then eventHandlingNeeded, terminateSimulation,
        # earlyReturn and lastSuccessfulTime, written by the FMU into buffers made once.
        self._step_out = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        return (True, *(ctypes.byref(x) for x in self._step_out))

    def _buffer_args(self, names: Sequence[str], ptr, what: str, type_: str = "Real") -> tuple:
        vrs = self._whole_arrays(names, what, type_)
        return (self._c, (ctypes.c_uint32 * len(vrs))(*vrs), len(vrs), ptr, len(names))

    # ----- life cycle -------------------------------------------------------------------------

    def setup(self, start: float, stop: float | None) -> None:
        self.time = None
        self._experiment = (start, stop)

    def enter_initialization(self) -> None:
        start, stop = self._experiment
        self._call("enterInitializationMode", None, start, stop)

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

    def _whole_arrays(self, names: Sequence[str], what: str, type_: str = "Real") -> list[int]:
        """The value references of ``names`` when they are whole arrays (and scalars), each
        with its elements in order; FMI 3 reads and writes an array only whole."""
        vrs, i = [], 0
        while i < len(names):
            e = self.variables[names[i]]
            if e.type != type_:
                raise ScenarioError(f"{self.described(names[i])}: not a {type_} variable")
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
