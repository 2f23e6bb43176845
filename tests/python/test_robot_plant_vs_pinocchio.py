"""The robot plant FMU (``dist/<Robot>/<Robot>Arm.fmu``) against Pinocchio's forward dynamics.

Both integrate ``M(q) q̈ = τ − C(q, q̇) q̇ − G(q) − F(q̇)`` from rest at the FMU's ``q0``
(mid-range) under the same torque history, held over each 1 ms communication step (zero-order
hold, as the FMU holds its input):

* the plant FMU with ``integrator = dopri54``, ``rel_tol = abs_tol = 1e-12``, ``disturbance =
  none``, no noise, armature and friction as the description has them (its defaults);
* Pinocchio 4.1.0 (``pin.aba``) on the model built from the description the FMU carries
  (``resources/*.dh``, written as URDF by ``examples/rigid_body_eval.rs``), with
  ``model.armature`` and the gravity from the description, and the same friction added on the
  Python side, ``F_i = b_i q̇_i + f_c,i tanh(q̇_i / v_s)`` (the FMU's regularised Coulomb
  friction, ``v_s`` its ``coulomb_velocity``); integrated by SciPy's DOP853 with rtol = atol =
  1e-12, restarted at every step.

The torque history is a PD with gravity compensation about a reference that starts at rest
and ramps every joint at 0.25 rad/s, alternating in sign (0.28 to 0.4 rad in 2 s), recorded while
integrating the Pinocchio model. A ramp rather than an oscillation because the replay is open
loop: a joint whose velocity crosses zero passes the steep part of the regularised Coulomb
friction (slope ``f_c / v_s``), where an explicit integrator's accuracy is what limits the
check. (With ``v_s = 0.01 rad/s`` and an oscillating history, DOP853 at 1e-12 differed from
DOP853 at 1e-13 by 7e-8 rad on the Panda: too little to check 1e-8; with the ramp and the
default ``v_s = 0.1 rad/s`` the two differ by 2.4e-11 rad.)

Stated tolerance: max |q_FMU − q_Pinocchio| ≤ 1e-8 rad over the 2 s, and 1e-7 rad/s for q̇.
Measured: Panda 1.1e-11 rad (8.8e-11 rad/s), PUMA 560 1.2e-14 rad (7.6e-13 rad/s). What the
FMU needs for 1e-8 rad: both robots meet it from rel_tol = abs_tol = 1e-8 on (Panda 3.4e-9
rad, PUMA 560 7.8e-14 rad; the defaults rel_tol = 1e-8, abs_tol = 1e-10 give 2.2e-10 and
7.8e-14), with ``dopri_max_step`` at its default 1 ms.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.integrate import solve_ivp

from astsmc_harness.core.paths import dist_dir, fmu_paths

REPO = Path(__file__).resolve().parents[2]
H = 1e-3
STOP = 2.0
TOL_Q = 1e-8  # rad
TOL_DQ = 1e-7  # rad/s
ROBOTS = ["Panda", "Puma560"]


@pytest.fixture(scope="module")
def exe() -> Path:
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "rigid_body_eval"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "examples" / "rigid_body_eval"


def plant_fmu(robot: str) -> Path:
    path = fmu_paths(dist_dir(), robot)["Plant"]
    if not path.is_file():
        pytest.fail(f"missing {path} — build it with ./build-fmu.sh", pytrace=False)
    return path


def run(exe: Path, args: list[str]) -> str:
    p = subprocess.run([str(exe), *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


class Reference:
    """Pinocchio's model of the description inside the FMU, with its armature and friction."""

    def __init__(self, exe: Path, fmu: Path, tmp: Path):
        with zipfile.ZipFile(fmu) as zf:
            name = next(n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".dh"))
            desc = tmp / Path(name).name
            desc.write_bytes(zf.read(name))
        self.model = pin.buildModelFromXML(run(exe, ["urdf", str(desc)]))
        meta = {}
        for line in run(exe, ["info", str(desc)]).splitlines():
            key, *vals = line.split()
            meta[key] = np.array([float(v) for v in vals])
        self.model.gravity.linear = meta["gravity"]
        self.model.armature = meta["armature"]
        self.data = self.model.createData()
        self.n = self.model.nv
        self.viscous, self.coulomb = meta["viscous"], meta["coulomb"]
        start = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
        # the FMU's defaults are the description's: what it simulates unless told otherwise
        for base, value in (("armature", meta["armature"]), ("viscous", self.viscous), ("coulomb", self.coulomb)):
            np.testing.assert_array_equal([float(start[f"{base}[{i}]"]) for i in range(1, self.n + 1)], value)
        self.v_s = float(start["coulomb_velocity"])
        self.q0 = np.array([float(start[f"q0[{i}]"]) for i in range(1, self.n + 1)])

    def rhs(self, _t: float, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        q, dq = x[: self.n], x[self.n :]
        friction = self.viscous * dq + self.coulomb * np.tanh(dq / self.v_s)
        return np.concatenate([dq, pin.aba(self.model, self.data, q, dq, tau - friction)])

    def pd_run(self, min_inertia: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
        """The torque history (one row per step) and the states at the communication points.

        The gains scale with the diagonal of ``M(q0)``, floored at ``min_inertia`` (kg·m²).
        The floor must stay well below ``kd·H / 2`` over an arm's lightest joint, or the PD,
        held over each step, is unstable there and the replay spins that joint up."""
        n, steps = self.n, int(round(STOP / H))
        m = np.maximum(np.diag(pin.crba(self.model, self.data, self.q0)), min_inertia)
        kp, kd = 100.0 * m, 20.0 * m  # 10 rad/s on the nominal diagonal inertia
        sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        x = np.concatenate([self.q0, np.zeros(n)])
        states, taus = [x], []
        for k in range(steps):
            t = k * H
            q_ref = self.q0 + sign * 0.25 * (t - (1.0 - np.exp(-5.0 * t)) / 5.0)
            tau = pin.computeGeneralizedGravity(self.model, self.data, x[:n]) + kp * (q_ref - x[:n]) - kd * x[n:]
            taus.append(tau.copy())
            sol = solve_ivp(self.rhs, (t, t + H), x, method="DOP853", rtol=1e-12, atol=1e-12, args=(tau,))
            assert sol.success, sol.message
            x = sol.y[:, -1]
            states.append(x)
        return np.array(taus), np.array(states)


def fmu_run(fmu: Path, taus: np.ndarray, extra: dict[str, float] | None = None) -> np.ndarray:
    """The FMU's true state (q_true, dq_true) at every communication point under ``taus``."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    items = {
        v.name: {it.name: int(it.value) for it in v.declaredType.items}
        for v in md.modelVariables
        if v.type == "Enumeration"
    }
    n = taus.shape[1]
    tmp = tempfile.mkdtemp(prefix="astsmc_pin_")
    try:
        extract(str(fmu), tmp)
        slave = FMU2Slave(
            guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arm"
        )
        slave.instantiate()
        try:
            slave.setupExperiment(startTime=0.0)
            slave.setInteger(
                [vr["disturbance"], vr["integrator"]], [items["disturbance"]["none"], items["integrator"]["dopri54"]]
            )
            reals = {"noise_q": 0.0, "noise_dq": 0.0, "rel_tol": 1e-12, "abs_tol": 1e-12} | (extra or {})
            slave.setReal([vr[k] for k in reals], list(reals.values()))
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            outs = [vr[f"q_true[{i}]"] for i in range(1, n + 1)] + [vr[f"dq_true[{i}]"] for i in range(1, n + 1)]
            ins = [vr[f"tau[{i}]"] for i in range(1, n + 1)]
            rows = [slave.getReal(outs)]
            for k, tau in enumerate(taus):
                slave.setReal(ins, list(tau))
                slave.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
                rows.append(slave.getReal(outs))
            slave.terminate()
        finally:
            slave.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return np.array(rows)


@pytest.fixture(scope="module", params=ROBOTS)
def case(request, exe, tmp_path_factory):
    fmu = plant_fmu(request.param)
    ref = Reference(exe, fmu, tmp_path_factory.mktemp(request.param))
    taus, states = ref.pd_run()
    return request.param, fmu, ref, taus, states


def test_plant_fmu_agrees_with_pinocchio(case):
    robot, fmu, ref, taus, states = case
    n = ref.n
    got = fmu_run(fmu, taus)
    assert got.shape == states.shape
    dq_err = float(np.max(np.abs(got[:, n:] - states[:, n:])))
    q_err = float(np.max(np.abs(got[:, :n] - states[:, :n])))
    print(f"{robot}: max |Δq| {q_err:.2e} rad, max |Δq̇| {dq_err:.2e} rad/s over {STOP:g} s")
    # the motion is not trivial: every joint travels, friction and gravity are at work
    assert np.all(np.ptp(states[:, :n], axis=0) > 0.2)
    assert q_err <= TOL_Q, f"{robot}: the plant FMU differs from Pinocchio by {q_err:.3e} rad"
    assert dq_err <= TOL_DQ, f"{robot}: the plant FMU differs from Pinocchio by {dq_err:.3e} rad/s"


def test_the_comparison_sees_the_friction(case):
    """Without its Coulomb friction the FMU is far from the reference: the check is not vacuous."""
    robot, fmu, ref, taus, states = case
    got = fmu_run(fmu, taus, {f"coulomb[{i}]": 0.0 for i in range(1, ref.n + 1)})
    assert float(np.max(np.abs(got[:, : ref.n] - states[:, : ref.n]))) > 1e3 * TOL_Q
