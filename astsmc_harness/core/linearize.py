"""The plant linearised at an operating point, from its FMU's exact directional derivatives.

``astsmc linearize Panda --q 0,-0.785,0,-2.356,0,1.571,0.785`` (or :func:`linearize`) opens a
plant FMU through its Model Exchange face (FMI 2.0), puts it in Continuous-Time Mode at the
operating point ``x = (q, q̇)``, ``u = τ`` and asks ``fmi2GetDirectionalDerivative`` for the
columns of

    A = ∂ẋ/∂x  (nx × nx),   B = ∂ẋ/∂u  (nx × nu),

one seed vector per column (``e_j``). The FMU computes them analytically (the derivatives of
the articulated-body algorithm), so they are exact to rounding, not differenced. ``x`` is the
FMU's continuous states in the order of its ``<Derivatives>`` (``q[1..n]``, ``dq[1..n]`` and any
other state the plant declares), ``u`` its inputs ``tau[1..n]`` (``inputs=`` picks others, such as
``tau_ext``).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, fmi2EventInfo, fmi2False, fmi2True
from numpy.typing import ArrayLike

from .errors import ScenarioError
from .fmu import ModelInfo
from .paths import FMU_FILES, dist_dir, robot_dir, robot_fmu_files


@dataclass(frozen=True)
class Linearization:
    """``ẋ ≈ xdot + A (x − x0) + B (u − u0)`` near the operating point ``(x0, u0)``."""

    A: np.ndarray
    B: np.ndarray
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    #: the state derivatives at the operating point.
    xdot: np.ndarray

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of ``A``, sorted by real part then imaginary part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, ev.real))]

    def write(self, folder: Path | str) -> list[Path]:
        """``A.csv``, ``B.csv`` (a header row of the column names, rows in the order of
        ``x_names``), ``A.npy``, ``B.npy`` and ``operating_point.csv`` into ``folder``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, mat, cols in (("A", self.A, self.x_names), ("B", self.B, self.u_names)):
            csv = out / f"{name}.csv"
            np.savetxt(csv, mat, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
            npy = out / f"{name}.npy"
            np.save(npy, mat)
            paths += [csv, npy]
        op = out / "operating_point.csv"
        rows = [f"{n},{v!r},{d!r}" for n, v, d in zip(self.x_names, self.x0.tolist(), self.xdot.tolist(), strict=True)]
        rows += [f"{n},{v!r}," for n, v in zip(self.u_names, self.u0.tolist(), strict=True)]
        op.write_text("name,value,derivative\n" + "\n".join(rows) + "\n")
        paths.append(op)
        return paths


def plant_fmu(robot: str, fmu_dir: Path | str | None = None) -> Path:
    """The plant FMU of ``robot``: a path to an ``.fmu``, ``TwoLinkArm`` (the paper's arm, in
    ``dist/``) or a robot's name (``Panda`` → ``dist/Panda/PandaArm.fmu``)."""
    p = Path(robot)
    if p.suffix == ".fmu":
        if not p.is_file():
            raise ScenarioError(f"{robot}: no such FMU")
        return p
    if robot in ("TwoLinkArm", "2link", "two-link"):
        path = (Path(fmu_dir) if fmu_dir is not None else dist_dir()) / FMU_FILES["Plant"]
    else:
        path = robot_dir(fmu_dir, robot) / robot_fmu_files(robot)["Plant"]
    if not path.is_file():
        raise ScenarioError(f"{path}: no plant FMU for {robot!r} (build it with ./build-fmu.sh)")
    return path


def linearize(
    fmu: Path | str,
    q: ArrayLike,
    dq: ArrayLike | None = None,
    tau: ArrayLike | None = None,
    parameters: Mapping[str, Any] | None = None,
    inputs: str = "tau",
    time: float = 0.0,
) -> Linearization:
    """Linearise the plant FMU ``fmu`` at ``q`` (rad), ``dq`` (rad/s, default 0), ``tau``
    (N·m, default 0) and time ``time`` (s; the disturbance is a function of time), with
    ``parameters`` (name → value, as ``--set`` takes them) set before initialization."""
    path = Path(fmu)
    md = read_model_description(str(path), validate=False)
    if md.modelExchange is None:
        raise ScenarioError(f"{path}: the FMU has no Model Exchange interface")
    derivs = list(md.derivatives)
    if not derivs:
        raise ScenarioError(f"{path}: the modelDescription lists no <Derivatives>")
    info = ModelInfo("Plant", path)
    states = [d.variable.derivative for d in derivs]
    x_names = tuple(s.name for s in states)
    u_names = tuple(n for n in info.names("input") if n.split("[")[0] == inputs)
    if not u_names:
        raise ScenarioError(f"{path}: no Real input {inputs}[i]")
    n_q = sum(1 for n in x_names if n.startswith("q["))
    q_vec = _vector("q", q, n_q)
    dq_vec = _vector("dq", dq if dq is not None else [0.0] * n_q, n_q)
    u0 = _vector(inputs, tau if tau is not None else [0.0] * len(u_names), len(u_names))
    values = info.resolve(dict(parameters or {}))

    unzip = Path(tempfile.mkdtemp(prefix="astsmc_lin_"))
    fmu2 = None
    try:
        extract(str(path), unzipdir=str(unzip))
        fmu2 = FMU2Model(
            guid=md.guid,
            unzipDirectory=str(unzip),
            modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName="linearize",
        )
        fmu2.instantiate()
        fmu2.setupExperiment(startTime=time)
        _set_values(fmu2, info, values)
        fmu2.enterInitializationMode()
        fmu2.exitInitializationMode()
        event = fmi2EventInfo()
        event.newDiscreteStatesNeeded = fmi2True
        while event.newDiscreteStatesNeeded != fmi2False:
            fmu2.fmi2NewDiscreteStates(fmu2.component, ctypes.byref(event))
        fmu2.enterContinuousTimeMode()
        nx = len(states)
        x = (ctypes.c_double * nx)()
        fmu2.getContinuousStates(x, nx)
        x0 = np.array(x[:])
        by_name = {n: i for i, n in enumerate(x_names)}
        for k in range(n_q):
            x0[by_name[f"q[{k + 1}]"]] = q_vec[k]
            if f"dq[{k + 1}]" in by_name:
                x0[by_name[f"dq[{k + 1}]"]] = dq_vec[k]
        x[:] = x0.tolist()
        fmu2.setTime(time)
        fmu2.setContinuousStates(x, nx)
        fmu2.setReal([info.vr(n) for n in u_names], u0.tolist())
        dx = (ctypes.c_double * nx)()
        fmu2.getDerivatives(dx, nx)
        xdot = np.array(dx[:])
        unknowns = [d.variable.valueReference for d in derivs]
        knowns = [s.valueReference for s in states] + [info.vr(n) for n in u_names]
        cols = []
        for vr in knowns:
            cols.append(np.array(fmu2.getDirectionalDerivative(unknowns, [vr], [1.0])))
        jac = np.column_stack(cols)
        fmu2.terminate()
    finally:
        if fmu2 is not None:
            try:
                fmu2.freeInstance()
            except Exception:
                pass
            fmu2.freeLibrary()
        shutil.rmtree(unzip, ignore_errors=True)
    return Linearization(A=jac[:, :nx], B=jac[:, nx:], x_names=x_names, u_names=u_names, x0=x0, u0=u0, xdot=xdot)


def _vector(name: str, values: ArrayLike, n: int) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    if v.size != n:
        raise ScenarioError(f"--{name}: expected {n} values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ScenarioError(f"--{name}: every value must be finite")
    return v


def _set_values(fmu2: FMU2Model, info: ModelInfo, values: Mapping[str, Any]) -> None:
    for name, val in values.items():
        v = info.variables[name]
        if v.type == "Real":
            fmu2.setReal([v.valueReference], [float(val)])
        elif v.type in ("Integer", "Enumeration"):
            fmu2.setInteger([v.valueReference], [int(val)])
        elif v.type == "Boolean":
            fmu2.setBoolean([v.valueReference], [bool(val)])
