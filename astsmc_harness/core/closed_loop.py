"""The closed loop JointTrajectory → SlidingModeController ↔ plant (TwoLinkArm, or a robot's
``<Robot>Arm`` for N joints) and its masters.

Connections are made by variable name: every Real input of the controller is fed by the
output of the same name of the trajectory or the plant (``q_ref[i]``, ``dq_ref[i]``,
``ddq_ref[i]`` from the trajectory, ``q[i]``, ``dq[i]`` from the plant), and every Real input
of the plant by the controller output of the same name (``tau[i]``). Before a run,
:func:`check_wiring` refuses an open loop: every other input must be set by the run's
parameters or be *held* at its start value on purpose (:data:`HELD_INPUTS`: the plant's
``tau_ext[i]``), and every connection must join an output to an input of the same (Real) type.
``connect`` renames variables of a component for the harness (``{"Plant.theta": "q"}``), so
that an FMU naming them differently is connected by the same rule. :func:`connections`
derives the list from the modelDescriptions; the SSP writer uses the same list. Nothing here
knows the number of joints: it is what the modelDescriptions declare (``tau[1..N]``).

Masters (fixed communication step ``h``, ``t_k`` = communication points):

``gauss-seidel`` (default)
    At each ``t_k``: trajectory outputs and plant outputs → controller inputs; read the
    controller's ``tau`` (direct feedthrough, so it reflects the inputs just set) → plant
    inputs; then ``doStep(t_k, h)`` on all three. This is the order of the pure-Rust loop
    ``ref = traj(t); tau = ctrl.output(q(t), dq(t), ref); plant.step(t, h, tau);
    ctrl.advance(h)`` and reproduces it.
``jacobi``
    Every FMU reads its inputs from the outputs all FMUs had at ``t_k`` (read after the
    previous step, before any input of ``t_k`` is set), then all step. The controller's
    ``tau`` applied on ``[t_k, t_k+1)`` is therefore computed from the measurements of
    ``t_{k-1}``: one step of delay, as in fmpy's SSP master and libcosim's fixed-step one.
    ``jacobi_init`` chooses the values on the connections before the first step:
    ``"consistent"`` (default; repeated exchange at ``t_0`` in initialization mode until the
    direct feedthrough settles, as libcosim's ``initialize()`` does) or ``"zero"`` (all
    connections start at 0, as ``fmpy.ssp.simulate_ssp`` does).

Time grid: ``"accumulate"`` (default) gives ``t_{k+1} = t_k + h`` in floating point and steps
by ``h``, as the Rust loop and fmpy do; ``"ns"`` gives ``t_k = t_0 + (k·h_ns)/1e9`` on an integer
nanosecond grid and steps by ``t_{k+1} − t_k``, as libcosim does. They differ by rounding only.

Recording: row ``k`` holds every Real output of every FMU at ``t_k`` — for Gauss–Seidel after
the inputs of ``t_k`` are set (so ``Controller.tau`` is the torque applied on ``[t_k, t_k+1)``),
for Jacobi the values read at ``t_k`` (the same holds) — then every Integer output (a robot
plant's ``at_limit[i]`` and ``limit_contacts``; recorded, never exchanged), read after the
Reals. The last row (``t_N``) is recorded after the final exchange, without a further step.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description

from .errors import FmuCallError, ScenarioError
from .fmu import FmuComponent, ModelInfo, array_base
from .fmu3 import Fmu3Component
from .fmu_me import MePlantComponent
from .paths import FMU_FILES, canonical_role, fmu_paths
from .progress import Progress
from .results import SimulationResult
from .scenario import Experiment, ParamSet, parse_connect

ROLES = tuple(FMU_FILES)  # ("Trajectory", "Controller", "Plant")
#: The order in which inputs are fed, per role (Gauss–Seidel: trajectory, controller, plant).
GS_ORDER = ("Trajectory", "Controller", "Plant")
#: The order of the outputs in the row (and the recorded columns): each consumer's sources
#: then lie side by side (the controller reads the trajectory's outputs and the plant's q, dq;
#: the plant reads the controller's tau), so inputs are set straight from the row.
ROW_ORDER = ("Trajectory", "Plant", "Controller")
TIME_GRIDS = ("accumulate", "ns")
JACOBI_INITS = ("consistent", "zero")
#: How the plant is run: ``cs`` its own integrator (Co-Simulation), ``me`` its Model Exchange
#: face integrated by CVODE (:class:`~astsmc_harness.core.fmu_me.MePlantComponent`).
PLANT_INTERFACES = ("cs", "me")
_ALL_TYPES = ("Real", "Integer", "Enumeration", "Boolean", "String")


@dataclass(frozen=True)
class Connection:
    source: str  # role
    output: str  # variable name
    target: str
    input: str

    def __str__(self) -> str:
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


#: Inputs the standard loop leaves at their start value on purpose: the plant's extra
#: external torque (0 N·m unless set). Every other input must be connected or set.
HELD_INPUTS = ("Plant.tau_ext",)


def plan_connections(components: Mapping[str, ModelInfo]) -> tuple[list[Connection], list[tuple[tuple[str, str], str]]]:
    """Connections by name (see the module docstring), and what is wrong with the wiring.

    An input is fed by the output of the same name of another component; the two must have
    the same type, and only Real connections are exchanged. A same-named variable that is not
    an output (a parameter, a local) cannot feed it; two outputs of that name make it ambiguous.
    Inputs that no variable of another component names are not problems here: whether they
    are set is a question of the run's parameters (:func:`check_wiring`)."""
    result: list[Connection] = []
    problems: list[tuple[tuple[str, str], str]] = []  # ((target role, input), what is wrong)
    for role in GS_ORDER:
        comp = components[role]
        for name in comp.names("input", types=_ALL_TYPES):
            target = comp.variables[name]
            others = [(r, components[r]) for r in GS_ORDER if r != role and name in components[r].variables]
            outs = [(r, c) for r, c in others if c.variables[name].causality == "output"]
            if len(outs) > 1:
                problems.append(
                    (
                        (role, name),
                        f"{comp.described(name)} matches outputs of {', '.join(r for r, _ in outs)}: ambiguous",
                    )
                )
            elif outs:
                r, src = outs[0]
                stype = src.variables[name].type
                if stype != target.type:
                    problems.append(
                        (
                            (role, name),
                            f"{src.described(name)} -> {comp.described(name)}: type {stype} feeds {target.type}",
                        )
                    )
                elif target.type != "Real":
                    problems.append(
                        (
                            (role, name),
                            f"{src.described(name)} -> {comp.described(name)}: "
                            f"{target.type} connections are not supported (Real only)",
                        )
                    )
                else:
                    result.append(Connection(r, name, role, name))
            elif others:
                r, src = others[0]
                v = src.variables[name]
                problems.append(
                    (
                        (role, name),
                        f"{comp.described(name)} would be fed by {src.described(name)}, "
                        f"but that is a {v.causality} ({v.type}), not an output",
                    )
                )
    return result, problems


def connections(components: Mapping[str, ModelInfo]) -> list[Connection]:
    """The connections by name; raises :class:`ScenarioError` if any is wrong (see
    :func:`plan_connections`)."""
    conns, problems = plan_connections(components)
    if problems:
        raise ScenarioError("the connections by name are wrong:\n  " + "\n  ".join(t for _, t in problems))
    return conns


def _is_held(role: str, name: str, held: Sequence[str]) -> bool:
    return f"{role}.{name}" in held or f"{role}.{array_base(name)[0]}" in held


def check_wiring(
    components: Mapping[str, ModelInfo],
    resolved: Mapping[str, Mapping[str, Any]],
    held: Sequence[str] = HELD_INPUTS,
    conns: Sequence[Connection] | None = None,
    problems: Sequence[tuple[tuple[str, str], str]] | None = None,
) -> None:
    """Refuse an open loop: every input must be connected, set by the run's parameters
    (``resolved``: role -> {variable: value}) or listed in ``held``; every connection must
    join an output to an input of the same type. Raises one :class:`ScenarioError` listing
    every unconnected input and every wrong connection."""
    if conns is None or problems is None:
        conns, problems = plan_connections(components)
    fed = {(c.target, c.input) for c in conns}
    read = {(c.source, c.output) for c in conns}
    inputs = [(r, n) for r in GS_ORDER for n in components[r].names("input", types=_ALL_TYPES)]
    wrong = {target for target, _ in problems}
    n_held = sum(1 for r, n in inputs if (r, n) not in fed and _is_held(r, n, held))
    open_ = [
        (r, n)
        for r, n in inputs
        if (r, n) not in fed and (r, n) not in wrong and n not in resolved.get(r, {}) and not _is_held(r, n, held)
    ]
    if not open_ and not problems:
        return
    lines = [
        f"the closed loop is not fully connected: {len(conns)} connections for {len(inputs)} inputs "
        f"({len(open_)} unconnected, {len(problems)} wrong, {n_held} held at their start value: "
        f"{', '.join(held) or 'none'})"
    ]
    if open_:
        lines.append("unconnected inputs (nothing feeds them, nothing sets them):")
        for r, n in open_:
            line = f"  {components[r].described(n)}"
            idx = array_base(n)[1]
            unread = (
                []
                if idx is None
                else [
                    f"{o}.{m}"
                    for o in GS_ORDER
                    if o != r
                    for m in components[o].names("output")
                    if (o, m) not in read and array_base(m)[1] == idx
                ]
            )
            if unread:
                line += f"; unread outputs of index {idx}: {', '.join(unread)}"
            lines.append(line)
    if problems:
        lines.append("wrong connections:")
        lines += [f"  {text}" for _, text in problems]
    lines.append(
        "Connections are made by name. Map a variable named differently with --connect "
        "'Plant.theta[1]=q[1]' (or a [connect] table in the scenario file; an array at once: "
        "'Plant.theta=q'), or set the input (--set Component.name=value)."
    )
    raise ScenarioError("\n".join(lines))


def _time_grid(exp: Experiment, grid: str) -> np.ndarray:
    n = exp.n_steps
    if grid == "accumulate":
        t = np.empty(n + 1)
        x = exp.start
        for k in range(n + 1):
            t[k] = x
            x += exp.step
        return t
    if grid == "ns":
        h_ns = round(exp.step * 1e9)
        if abs(h_ns / 1e9 - exp.step) > 1e-15 * max(1.0, exp.step):
            raise ScenarioError(f"time grid 'ns' needs a step that is a whole number of ns (got {exp.step})")
        t0_ns = round(exp.start * 1e9)
        return np.array([(t0_ns + k * h_ns) / 1e9 for k in range(n + 1)])
    raise ScenarioError(f"time grid must be one of {TIME_GRIDS} (got {grid!r})")


class ClosedLoop:
    """The three FMUs, extracted and instantiated once; :meth:`run` runs one experiment.

    Reuse: each :meth:`run` after the first resets the instances with ``fmi2Reset`` (the FMUs
    return to their start values) before applying the run's parameters, so a worker can run
    many scenarios/parameter sets on one set of instances::

        with ClosedLoop() as loop:                 # FMUs from dist/
            for sigma in (0.01, 0.05):
                res = loop.run(exp, {"Controller": {"sigma": sigma}})
                print(res.metrics()["joints"][0]["rms_e_ss"])

    ``fmus`` maps role → FMU path (default: ``dist/``); ``fmu_dir`` picks another folder;
    ``robot`` (``"Panda"``) the robot's folder ``<fmu_dir>/<robot>/`` with its plant
    ``<robot>Arm.fmu`` (:func:`~astsmc_harness.core.paths.fmu_paths`).
    """

    def __init__(
        self,
        fmu_dir: str | Path | None = None,
        fmus: Mapping[str, str | Path] | None = None,
        logging_on: bool = False,
        echo_log: bool = False,
        instance_prefix: str = "",
        connect: Mapping[str, Any] | None = None,
        held_inputs: Sequence[str] = HELD_INPUTS,
        robot: str | None = None,
        plant_interface: str = "cs",
    ):
        if plant_interface not in PLANT_INTERFACES:
            raise ScenarioError(f"plant_interface must be one of {PLANT_INTERFACES} (got {plant_interface!r})")
        self.robot = robot
        self.plant_interface = plant_interface
        paths = fmu_paths(fmu_dir, robot)
        if fmus:
            for role, p in fmus.items():
                paths[canonical_role(role)] = Path(p)
        self.paths = paths
        #: role -> {FMU's name: harness name}, from ``connect``
        #: (see :func:`~astsmc_harness.core.scenario.parse_connect`)
        self.renames = parse_connect(connect or {}, "connect")
        self.held_inputs = tuple(held_inputs)
        self.components: dict[str, FmuComponent | Fmu3Component] = {}
        try:
            for role in ROLES:
                self.components[role] = open_component(
                    role,
                    paths[role],
                    model_exchange=role == "Plant" and plant_interface == "me",
                    instance_name=instance_prefix + role,
                    logging_on=logging_on,
                    echo_log=echo_log,
                    renames=self.renames.get(role),
                )
        except BaseException:
            self.close()
            raise
        # Wrong connections are reported with the unconnected inputs before the first run.
        self.connections, self.wiring_problems = plan_connections(self.components)
        self._used = False
        self.runs = 0
        self._build_buffers()

    # ----- context manager / cleanup --------------------------------------------------------

    def close(self) -> None:
        for comp in self.components.values():
            comp.close()
        self.components = {}

    def __enter__(self) -> ClosedLoop:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ----- signals ------------------------------------------------------------------------

    def _build_buffers(self) -> None:
        self.output_names: dict[str, list[str]] = {r: c.names("output") for r, c in self.components.items()}
        self.columns: list[str] = []
        self._slices: dict[str, slice] = {}
        pos = 0
        for role in ROW_ORDER:
            names = self.output_names[role]
            self._slices[role] = slice(pos, pos + len(names))
            self.columns += [f"{role}.{n}" for n in names]
            pos += len(names)
        self._row = np.zeros(pos)  # all outputs at the current communication point
        # Integer outputs (a plant's at_limit[i], limit_contacts) are recorded, not exchanged:
        # columns after the Real ones, read after the Reals at each communication point.
        self.integer_names: dict[str, list[str]] = {
            r: c.names("output", types=("Integer",)) for r, c in self.components.items()
        }
        self.integer_columns = [f"{r}.{n}" for r in ROW_ORDER for n in self.integer_names[r]]
        self._int_row = np.zeros(len(self.integer_columns), dtype=np.int32)
        int_readers = []
        ipos = 0
        for role in ROW_ORDER:
            names = self.integer_names[role]
            if names:
                ints = self._int_row[ipos : ipos + len(names)]
                int_readers.append(self.components[role].integer_reader(names, ints))
                ipos += len(names)
        self._int_readers = int_readers
        col_index = {c: i for i, c in enumerate(self.columns)}
        self._readers = {}
        for role, comp in self.components.items():
            view = self._row[self._slices[role]]  # contiguous view into the row
            self._readers[role] = comp.real_reader(self.output_names[role], view) if len(view) else (lambda: None)
        # Input gathering per target: indices into the row, and the setter from a buffer.
        self._gather: dict[str, tuple[np.ndarray, np.ndarray, Callable[[], None]]] = {}
        # Where a target's sources lie side by side in the row, its inputs are set straight
        # from that slice (value references listed in row order): no copy per step.
        self._direct: dict[str, Callable[[], None]] = {}
        for role, comp in self.components.items():
            conns = [c for c in self.connections if c.target == role]
            if not conns:
                continue
            conns.sort(key=lambda c: col_index[f"{c.source}.{c.output}"])
            idx = np.array([col_index[f"{c.source}.{c.output}"] for c in conns], dtype=np.intp)
            buf = np.zeros(len(conns))
            inputs = [c.input for c in conns]
            self._gather[role] = (idx, buf, comp.real_writer(inputs, buf))
            if np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
                self._direct[role] = comp.real_writer(inputs, self._row[idx[0] : idx[0] + len(idx)])
        self.n_joints = sum(1 for n in self.output_names["Controller"] if n.startswith("tau["))

    # ----- one run ------------------------------------------------------------------------

    def _prepare(self, exp: Experiment, params: ParamSet) -> dict[str, dict[str, Any]]:
        """Reset if used, set up, resolve and apply parameters (instantiated state)."""
        resolved: dict[str, dict[str, Any]] = {}
        for comp_name, table in params.items():
            role = canonical_role(comp_name)
            resolved[role] = self.components[role].resolve(table)  # validate all before touching FMUs
        check_wiring(self.components, resolved, self.held_inputs, self.connections, self.wiring_problems)
        for comp in self.components.values():
            if self._used:
                comp.reset()
            comp.setup(exp.start, exp.stop)
        self._used = True
        for role, values in resolved.items():
            self.components[role].set_values(values)
        return resolved

    def _exchange(self, role: str) -> None:
        direct = self._direct.get(role)
        if direct is not None:
            direct()
            return
        g = self._gather.get(role)
        if g is not None:
            idx, buf, writer = g
            np.take(self._row, idx, out=buf)
            writer()

    def run(
        self,
        experiment: Experiment,
        parameters: ParamSet | None = None,
        master: str | None = None,
        time_grid: str = "accumulate",
        jacobi_init: str = "consistent",
        progress: Progress | bool | None = None,
        label: str = "run",
        record: bool = True,
        time_components: bool = False,
    ) -> SimulationResult:
        """Run one experiment with ``parameters`` (``{"Controller": {"sigma": 0.02}, ...}``).

        ``time_components``: also measure the wall time spent in each FMU's ``fmi2DoStep``
        (``meta["step_wall_s"]``, by role), e.g. the plant's share of a run; the clock is read
        twice per call, which costs about 0.1 µs each."""
        if not self.components:
            raise RuntimeError("ClosedLoop is closed")
        master = (master or experiment.master).lower()
        if master not in ("gauss-seidel", "jacobi"):
            raise ScenarioError(f"master must be gauss-seidel or jacobi (got {master!r})")
        if jacobi_init not in JACOBI_INITS:
            raise ScenarioError(f"jacobi_init must be one of {JACOBI_INITS}")
        times = _time_grid(experiment, time_grid)
        h = experiment.step
        n = len(times) - 1
        # "ns" (libcosim): each step is the difference of two grid points, not h itself
        steps = np.full(n, h) if time_grid == "accumulate" else np.diff(times)
        wall0 = _time.perf_counter()
        resolved = self._prepare(experiment, parameters or {})
        comps = self.components
        readers = self._readers
        row = self._row
        n_real, int_readers, int_row = row.size, self._int_readers, self._int_row
        width = n_real + int_row.size
        data = np.empty((n + 1, width)) if record else np.empty((1, width))
        steppers = {r: c.stepper() for r, c in comps.items()}
        step_wall = dict.fromkeys(comps, 0.0)
        if time_components:
            steppers = {r: _timed(f, step_wall, r) for r, f in steppers.items()}
        if isinstance(progress, Progress):
            prog = progress
        else:  # None: on unless ASTSMC_PROGRESS=0
            prog = Progress(
                label, experiment.start, experiment.stop, enabled=None if progress is None else bool(progress)
            )
        chunk = max(1, n // 200)
        t = times[0]
        try:
            for c in comps.values():
                c.enter_initialization()
            if master == "gauss-seidel":
                self._gs_exchange()
            elif jacobi_init == "consistent":
                # Propagate the initial values through the direct feedthrough (as libcosim).
                for _ in range(len(comps)):
                    for r in ROLES:
                        readers[r]()
                    for r in ROLES:
                        self._exchange(r)
            for c in comps.values():
                c.exit_initialization()
            step_t, step_c, step_p = steppers["Trajectory"], steppers["Controller"], steppers["Plant"]
            # What the master does at t_k before the steps: ``outputs`` fills the row (and, for
            # Gauss-Seidel, passes every value on in order); Jacobi's ``inputs(k)`` then sets the
            # inputs of t_k from the outputs of t_k, after they are recorded.
            outputs: Callable[[], None]
            inputs: Callable[[int], None] | None
            if master == "gauss-seidel":
                outputs, inputs = self._gs_exchange, None
            else:
                rt, rc, rp = readers["Trajectory"], readers["Controller"], readers["Plant"]
                ex = self._exchange
                zero_start = jacobi_init == "zero"

                def outputs() -> None:  # the outputs at t_k, before any input of t_k
                    rt()
                    rc()
                    rp()

                def inputs(k: int) -> None:
                    if k == 0 and zero_start:
                        # fmpy's SSP master: every connection holds 0 for the first step.
                        for _, buf, writer in self._gather.values():
                            buf[:] = 0.0
                            writer()
                    else:
                        ex("Controller")
                        ex("Plant")

            for k in range(n):
                t = times[k]
                outputs()
                if record:
                    data[k, :n_real] = row
                    if int_readers:
                        for read in int_readers:
                            read()
                        data[k, n_real:] = int_row
                if inputs is not None:
                    inputs(k)
                hk = steps[k]
                step_t(t, hk)
                step_c(t, hk)
                step_p(t, hk)
                if k % chunk == 0:
                    prog.update(t)
            t = times[n]
            outputs()
            data[n if record else 0, :n_real] = row
            for read in int_readers:
                read()
            data[n if record else 0, n_real:] = int_row
        except FmuCallError as exc:
            if exc.time is None:
                raise FmuCallError(exc.component, exc.model, exc.function, exc.status, float(t), exc.log) from None
            raise
        finally:
            wall = prog.finish(t)
        final_outputs = {}
        for role, c in comps.items():  # outputs the Real buffers do not carry (flags, counters)
            other = c.names("output", types=("Integer", "Enumeration", "Boolean"))
            for name, value in c.get_values(other).items():
                final_outputs[name if role == "Controller" else f"{role}.{name}"] = value
        for c in comps.values():
            c.terminate()
        self.runs += 1
        params_used = {}
        for role, values in resolved.items():
            params_used[role] = dict(values)
        meta = {
            "master": master,
            "time_grid": time_grid,
            "jacobi_init": jacobi_init if master == "jacobi" else None,
            "start": experiment.start,
            "stop": experiment.stop,
            "step": h,
            "n_steps": n,
            "t_ss": experiment.t_ss,
            "wall_time_s": _time.perf_counter() - wall0,
            "loop_wall_time_s": wall,
            "parameters": params_used,
            "warnings": {r: c.warnings for r, c in comps.items()},
            "connections": [str(c) for c in self.connections],
            "renames": {r: dict(m) for r, m in self.renames.items() if m},
            "controller_law": self._controller_law(),
            "final_outputs": final_outputs,
            "n_joints": self.n_joints,
            "robot": self.robot,
            "plant_interface": self.plant_interface,
        }
        if time_components:
            meta["step_wall_s"] = step_wall
        cols = {"time": times if record else times[-1:]}
        for i, name in enumerate(self.columns + self.integer_columns):
            cols[name] = data[:, i]
        return SimulationResult(cols, meta)

    def _gs_exchange(self) -> None:
        r = self._readers
        r["Trajectory"]()
        r["Plant"]()
        self._exchange("Controller")
        r["Controller"]()
        self._exchange("Plant")

    def _controller_law(self) -> str | None:
        ctrl = self.components["Controller"]
        if "controller" not in ctrl.variables:
            return None
        value = ctrl.get_values(["controller"])["controller"]
        return ctrl.enumeration_name("controller", value)


def _timed(step: Callable[[float, float], None], acc: dict[str, float], key: str) -> Callable[[float, float], None]:
    clock = _time.perf_counter

    def timed(t: float, h: float) -> None:
        t0 = clock()
        step(t, h)
        acc[key] += clock() - t0

    return timed


def run_scenario(
    loop: ClosedLoop,
    scenario,
    run: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    experiment: Experiment | None = None,
    **kwargs,
) -> SimulationResult:
    """Run one run of a :class:`~astsmc_harness.core.scenario.Scenario` on an existing loop."""
    robot = getattr(scenario, "robot", None)
    if robot is not None and loop.robot is not None and robot != loop.robot:
        raise ScenarioError(f"scenario {scenario.id} is for the robot {robot}; this loop has the FMUs of {loop.robot}")
    spec = scenario.run(run) if run is not None else scenario.runs[0]
    params = scenario.run_parameters(spec, overrides)
    exp = experiment or scenario.experiment
    res = loop.run(exp, params, label=kwargs.pop("label", f"{scenario.id} {spec.name}"), **kwargs)
    res.meta["scenario"] = scenario.id
    res.meta["run"] = spec.name
    return res


def open_component(
    role: str, fmu_path: str | Path, model_exchange: bool = False, **kwargs
) -> FmuComponent | Fmu3Component:
    """The component of ``role``: :class:`FmuComponent` for an FMI 2.0 FMU, the FMI 3.0 one
    (:class:`~astsmc_harness.core.fmu3.Fmu3Component`) for an FMI 3.0 FMU, and with
    ``model_exchange`` the FMI 2.0 Model Exchange face
    (:class:`~astsmc_harness.core.fmu_me.MePlantComponent`). (Here, not in fmu.py: fmu3.py
    builds on fmu.py, so fmu.py must not import it.)"""
    md = read_model_description(str(fmu_path), validate=False) if Path(fmu_path).is_file() else None
    if model_exchange:
        if md is not None and not str(md.fmiVersion).startswith("2."):
            raise ScenarioError(
                f"{fmu_path}: the Model Exchange plant is run through FMI 2.0 (this is FMI {md.fmiVersion})"
            )
        return MePlantComponent(role, fmu_path, **kwargs)
    if md is not None and str(md.fmiVersion).startswith("3."):
        return Fmu3Component(role, fmu_path, **kwargs)
    return FmuComponent(role, fmu_path, **kwargs)
