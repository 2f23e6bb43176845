"""A plant FMU through its FMI 2.0 **Model Exchange** face, integrated by fmpy's CVODE.

:class:`MePlantComponent` has the interface of :class:`~astsmc_harness.core.fmu.FmuComponent`,
so :class:`~astsmc_harness.core.closed_loop.ClosedLoop` runs it in the plant's role
(``astsmc run SCENARIO --plant-interface me``): the same variables, the same buffer calls, and
a ``step(t, h)`` that integrates the FMU's continuous states from ``t`` to ``t + h`` with the
inputs held (zero-order hold, as the Co-Simulation master holds them).

How a step is integrated:

- The inputs (``tau[i]``) change at every communication point, so the right-hand side jumps
  there: the solver is restarted (``CVodeReInit``) at ``t``, never carried across the jump.
- CVODE (BDF, dense Newton, fmpy's ``CVodeSolver``) runs at the relative tolerance
  ``rtol`` (default :data:`DEFAULT_RTOL`) with the absolute tolerance ``rtol`` times each
  state's nominal value.
- Events: a time event the FMU announces (``nextEventTime``), a state event (a root of the
  event indicators) and a step event (``fmi2CompletedIntegratorStep``) stop the integration,
  are handled in Event Mode (``fmi2NewDiscreteStates`` until nothing more is needed) and the
  solver restarts there.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from typing import Any

from fmpy.fmi2 import FMU2Model, fmi2Boolean, fmi2EventInfo, fmi2False, fmi2True
from fmpy.sundials import CVodeSolver

from .errors import FmuCallError
from .fmu import RAW_FUNCTIONS, FmuComponent

#: CVODE's default relative tolerance here: the ME plant then tracks the Co-Simulation plant
#: to about 1e-7 rad over a run (tests/python/test_model_exchange.py measures it).
DEFAULT_RTOL = 1e-10

#: The Model Exchange functions the component calls straight through fmpy's function table.
ME_FUNCTIONS = (
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
)


class _HeldInputs:
    """CVODE's input hook: the inputs are set by the master and held over the step."""

    def apply(self, time: float) -> None:
        pass


class MePlantComponent(FmuComponent):
    """An FMU instantiated as Model Exchange (``fmi2ModelExchange``) in the role ``role``."""

    _SLAVE = FMU2Model
    _UNZIP_PREFIX = "astsmc_me"
    _DO_STEP = "CVODE"  # named in errors of a step

    rtol: float = DEFAULT_RTOL

    def __init__(self, *args: Any, rtol: float | None = None, **kwargs: Any):
        if rtol is not None:
            if not rtol > 0:
                raise ValueError(f"rtol must be positive (got {rtol!r})")
            self.rtol = float(rtol)
        self._solver: CVodeSolver | None = None
        self._next_event: float | None = None
        super().__init__(*args, **kwargs)
        if self.model_description.modelExchange is None:
            self.close()
            raise FmuCallError(
                self.role,
                self.model,
                "read_model_description",
                None,
                None,
                [f"{self.path} has no Model Exchange interface"],
            )
        self.nx = self.model_description.numberOfContinuousStates
        self.nz = self.model_description.numberOfEventIndicators

    def _raw_functions(self) -> Mapping[str, Any]:
        names = [n for n in RAW_FUNCTIONS if n != "fmi2DoStep"] + list(ME_FUNCTIONS)
        return {name: self.slave._functions[name] for name in names}

    # ----- life cycle ---------------------------------------------------------------------

    def reset(self) -> None:
        self._solver = None
        self._next_event = None
        super().reset()

    def exit_initialization(self) -> None:
        self._call("exitInitializationMode")
        self._event_iteration()
        self._call("enterContinuousTimeMode")

    def _event_iteration(self) -> None:
        """``fmi2NewDiscreteStates`` until the FMU needs no more; keeps the next time event."""
        info = fmi2EventInfo()
        fn = self._fn["fmi2NewDiscreteStates"]
        info.newDiscreteStatesNeeded = fmi2True
        while info.newDiscreteStatesNeeded != fmi2False:
            self.check(fn(self._c, ctypes.byref(info)), "fmi2NewDiscreteStates")
            if info.terminateSimulation != fmi2False:
                raise FmuCallError(
                    self.role, self.model, "fmi2NewDiscreteStates", None, self.time, list(self.log) + ["terminated"]
                )
        self._next_event = float(info.nextEventTime) if info.nextEventTimeDefined != fmi2False else None

    def _make_solver(self, t: float) -> CVodeSolver:
        fn, c, check = self._fn, self._c, self.check

        def call(name: str):
            f = fn[name]

            def run(ptr, n):
                status = f(c, ptr, n)
                if status:
                    check(status, name)

            return run

        def set_time(time: float) -> None:
            status = fn["fmi2SetTime"](c, time)
            if status:
                check(status, "fmi2SetTime")

        return CVodeSolver(
            nx=self.nx,
            nz=self.nz,
            get_x=call("fmi2GetContinuousStates"),
            set_x=call("fmi2SetContinuousStates"),
            get_dx=call("fmi2GetDerivatives"),
            get_z=call("fmi2GetEventIndicators"),
            get_nominals=call("fmi2GetNominalsOfContinuousStates"),
            set_time=set_time,
            input=_HeldInputs(),
            startTime=t,
            relativeTolerance=self.rtol,
            maxNumSteps=100_000,
        )

    def stepper(self):
        """A function ``step(t, h)`` integrating the continuous states over ``[t, t + h]``."""
        fn, c, check = self._fn, self._c, self.check
        completed = fn["fmi2CompletedIntegratorStep"]
        enter_event = fmi2Boolean()
        terminate = fmi2Boolean()

        def step(t: float, h: float) -> None:
            self.time = t
            if self._solver is None:
                self._solver = self._make_solver(t)
            else:
                self._solver.reset(t)  # the inputs jumped at t
            solver = self._solver
            t_end = t + h
            tc = t
            while tc < t_end:
                target = t_end
                if self._next_event is not None and tc < self._next_event < t_end:
                    target = self._next_event
                try:
                    state_event, _, tc = solver.step(tc, target)
                except RuntimeError as exc:
                    raise FmuCallError(self.role, self.model, "CVode", None, tc, list(self.log) + [str(exc)]) from None
                self.time = tc
                status = fn["fmi2SetTime"](c, tc)
                if status:
                    check(status, "fmi2SetTime")
                status = completed(c, fmi2True, ctypes.byref(enter_event), ctypes.byref(terminate))
                if status:
                    check(status, "fmi2CompletedIntegratorStep")
                time_event = self._next_event is not None and tc >= self._next_event
                if state_event or time_event or enter_event.value != fmi2False:
                    status = fn["fmi2EnterEventMode"](c)
                    if status:
                        check(status, "fmi2EnterEventMode")
                    self._event_iteration()
                    status = fn["fmi2EnterContinuousTimeMode"](c)
                    if status:
                        check(status, "fmi2EnterContinuousTimeMode")
                    solver.reset(tc)

        return step
