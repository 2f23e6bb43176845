"""The TwoLinkArm FMU through fmpy, against an independent Python model of the same arm.

The Python side derives the equations of motion from first principles instead of copying
the Rust code: the mass matrix from the Jacobians of the two point masses plus the joint
inertias, the potential from the heights of the masses, and the Coriolis/centrifugal and
gravity terms from Lagrange's equations with complex-step derivatives (exact to rounding).
scipy's DOP853 (rtol = atol = 1e-12) integrates it interval by interval with the torque held
over each communication step, as the FMU holds its inputs.

Nothing is skipped: the tests fail when dist/TwoLinkArm.fmu is missing (./build-fmu.sh).
"""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from scipy.integrate import solve_ivp

from astsmc_harness.core.paths import dist_dir

REPO = Path(__file__).resolve().parents[2]

# The paper's true arm (below eq. 37).
TRUE = dict(m1=0.5, m2=1.5, l1=1.0, l2=0.8, J1=5.0, J2=5.0, g=9.8)
OUTPUTS = ["q[1]", "q[2]", "dq[1]", "dq[2]", "q_true[1]", "q_true[2]", "dq_true[1]", "dq_true[2]", "energy"]


# ----- the independent model ------------------------------------------------------------------


def mass_matrix(q1, q2, p):
    """M(q) = m1 J1ᵀJ1 + m2 J2ᵀJ2 + diag(J1, J2), J_i the Jacobian of mass i's position.
    Works on complex q (for complex-step derivatives)."""
    s1, c1 = np.sin(q1), np.cos(q1)
    s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
    l1, l2 = p["l1"], p["l2"]
    ja = np.array([[-l1 * s1, 0.0], [l1 * c1, 0.0]])
    jb = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    return p["m1"] * ja.T @ ja + p["m2"] * jb.T @ jb + np.diag([p["J1"], p["J2"]])


def potential(q1, q2, p):
    """g times the heights of the masses (angles from the horizontal)."""
    y1 = p["l1"] * np.sin(q1)
    y2 = y1 + p["l2"] * np.sin(q1 + q2)
    return p["g"] * (p["m1"] * y1 + p["m2"] * y2)


CS = 1e-30  # complex step


def d_dq(f, q1, q2, i):
    """∂f/∂q_i by the complex step: Im f(q + i h e_i) / h, no cancellation error."""
    if i == 0:
        return np.imag(f(q1 + 1j * CS, q2)) / CS
    return np.imag(f(q1, q2 + 1j * CS)) / CS


def tau_d(t, scale=1.0):
    hf = 0.5 * math.sin(200.0 * math.pi * t)
    return scale * np.array([8.0 * math.sin(t) + hf, 6.0 * math.cos(2.0 * t) + hf])


def lagrange_rhs(t, x, tau, p, disturbance=True):
    """d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = τ, i.e. M q̈ = τ − Ṁ q̇ + ½ ∂(q̇ᵀMq̇)/∂q − ∂V/∂q."""
    q1, q2, dq1, dq2 = x
    dq = np.array([dq1, dq2])
    m = mass_matrix(q1, q2, p)
    dm = [d_dq(lambda a, b: mass_matrix(a, b, p), q1, q2, i) for i in range(2)]
    mdot = dm[0] * dq1 + dm[1] * dq2
    dT = np.array([0.5 * dq @ dm[i] @ dq for i in range(2)])
    dV = np.array([d_dq(lambda a, b: potential(a, b, p), q1, q2, i) for i in range(2)])
    f = np.asarray(tau, dtype=float) - mdot @ dq + dT - dV
    if disturbance:
        f = f + tau_d(t)
    ddq = np.linalg.solve(m, f)
    return [dq1, dq2, ddq[0], ddq[1]]


def printed_rhs(t, x, tau, p, disturbance=True):
    """Eq. (37) literally as printed (typos included): M = [[M11, M12], [M12, M11]],
    C = [[-C11 q̇1, -2 C11 q̇1], [0, C11 q̇2]], G1 = (m1+m2) l1 cos q2 + m2 l2 cos(q1+q2)."""
    q1, q2, dq1, dq2 = x
    m1, m2, l1, l2, J1, g = p["m1"], p["m2"], p["l1"], p["l2"], p["J1"], p["g"]
    m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * math.cos(q2) + J1
    m12 = m2 * l2**2 + m2 * l1 * l2 * math.cos(q2)
    c11 = m2 * l1 * l2 * math.sin(q2)
    cdq = np.array([-c11 * dq1 * dq1 - 2 * c11 * dq1 * dq2, c11 * dq2 * dq2])
    gv = g * np.array([(m1 + m2) * l1 * math.cos(q2) + m2 * l2 * math.cos(q1 + q2), m2 * l2 * math.cos(q1 + q2)])
    f = np.asarray(tau, dtype=float) - cdq - gv
    if disturbance:
        f = f + tau_d(t)
    ddq = np.linalg.solve(np.array([[m11, m12], [m12, m11]]), f)
    return [dq1, dq2, ddq[0], ddq[1]]


def energy(x, p):
    q1, q2, dq1, dq2 = x
    dq = np.array([dq1, dq2])
    return 0.5 * dq @ mass_matrix(q1, q2, p) @ dq + potential(q1, q2, p)


def torque_profile(t):
    """An open-loop torque that swings both joints over a wide range."""
    return np.array([15.0 + 10.0 * math.sin(2.0 * t), 4.0 + 5.0 * math.cos(3.0 * t)])


def reference(rhs, x0, h, n, p, disturbance=True):
    """States at t = h, 2h, ..., n h, torque held over each interval [k h, (k+1) h]."""
    x = np.array(x0, dtype=float)
    out = np.empty((n, 4))
    for k in range(n):
        t0 = k * h
        tau = torque_profile(t0)
        sol = solve_ivp(rhs, (t0, t0 + h), x, method="DOP853", rtol=1e-12, atol=1e-12, args=(tau, p, disturbance))
        assert sol.success, sol.message
        x = sol.y[:, -1]
        out[k] = x
    return out


# ----- the FMU ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def arm():
    path = dist_dir() / "TwoLinkArm.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing — build it with ./build-fmu.sh", pytrace=False)
    md = read_model_description(str(path))
    unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="twolinkarm_"))
    yield md, unzipdir
    shutil.rmtree(unzipdir, ignore_errors=True)


class Arm:
    """One TwoLinkArm instance driven step by step."""

    def __init__(self, arm, params=None, tolerance=None, name="arm", initialize=True):
        md, unzipdir = arm
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
        self.fmu.enterInitializationMode()
        items = {}
        for v in md.modelVariables:
            if v.declaredType is not None and v.declaredType.items:
                items[v.name] = {it.name: int(it.value) for it in v.declaredType.items}
        for key, value in (params or {}).items():
            var = self.vars[key]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(value)])
            elif var.type == "Enumeration":
                self.fmu.setInteger([var.valueReference], [items[key][value]])
            else:
                self.fmu.setInteger([var.valueReference], [int(value)])
        self.out_vrs = [self.vars[n].valueReference for n in OUTPUTS]
        self.tau_vrs = [self.vars[n].valueReference for n in ("tau[1]", "tau[2]")]
        self.t = 0.0
        if initialize:
            self.fmu.exitInitializationMode()

    def outputs(self):
        return dict(zip(OUTPUTS, self.fmu.getReal(self.out_vrs), strict=True))

    def step(self, h, tau):
        self.fmu.setReal(self.tau_vrs, [float(tau[0]), float(tau[1])])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def run(self, h, n, torque=torque_profile):
        """Outputs at t = h, ..., n h under `torque(t_k)` held over each step."""
        rows = []
        for k in range(n):
            self.step(h, torque(k * h))
            rows.append(self.fmu.getReal(self.out_vrs))
        return np.array(rows)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def true_state(rows):
    return rows[:, 4:8]


# ----- trajectory against scipy ---------------------------------------------------------------

HORIZON = 5.0


@pytest.fixture(scope="module")
def references():
    """The scipy trajectory for each communication step used below (computed once)."""
    return {h: reference(lagrange_rhs, [0.7, -0.1, 0.0, 0.0], h, round(HORIZON / h), TRUE) for h in (1e-3, 1e-2)}


@pytest.mark.parametrize("integrator", ["rk4", "dopri54"])
@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_trajectory_matches_scipy_dop853(arm, references, integrator, h):
    a = Arm(arm, {"integrator": integrator})
    try:
        rows = a.run(h, round(HORIZON / h))
    finally:
        a.close()
    ref = references[h]
    err_q = np.max(np.abs(true_state(rows)[:, :2] - ref[:, :2]))
    err_dq = np.max(np.abs(true_state(rows)[:, 2:] - ref[:, 2:]))
    print(f"{integrator}, h = {h}: max |Δq| = {err_q:.3e} rad, max |Δdq| = {err_dq:.3e} rad/s")
    assert err_q < 1e-8, f"max |q - q_scipy| = {err_q:.3e} rad"
    # The motion is not trivial: the joints travel far from the initial angles.
    assert np.ptp(ref[:, 0]) > 0.5 and np.ptp(ref[:, 1]) > 0.5
    # Without noise the measured outputs are the true ones.
    np.testing.assert_array_equal(rows[:, :4], rows[:, 4:8])


def test_disturbance_is_part_of_the_model(arm, references):
    """The reference with the disturbance is far from the FMU run without it: the agreement
    above needs the FMU to apply the same τd (and so could fail)."""
    a = Arm(arm, {"disturbance": "none"})
    try:
        rows = a.run(1e-3, round(HORIZON / 1e-3))
    finally:
        a.close()
    assert np.max(np.abs(true_state(rows)[:, :2] - references[1e-3][:, :2])) > 1e-3


def test_printed_form_matches_the_printed_equations(arm):
    h, n = 1e-3, 1000
    ref = reference(printed_rhs, [0.7, -0.1, 0.0, 0.0], h, n, TRUE)
    a = Arm(arm, {"model_form": "paper_printed"})
    try:
        rows = a.run(h, n)
    finally:
        a.close()
    err = np.max(np.abs(true_state(rows)[:, :2] - ref[:, :2]))
    assert err < 1e-8, f"max |Δq| = {err:.3e} rad"
    # And it is a different model from the consistent one.
    consistent = reference(lagrange_rhs, [0.7, -0.1, 0.0, 0.0], h, n, TRUE)
    assert np.max(np.abs(consistent[:, :2] - ref[:, :2])) > 1e-3


def test_energy_output_and_conservation(arm):
    """energy is ½ q̇ᵀMq̇ + V of the true state; with no torque and no disturbance it stays
    constant (also a check of the FMU's Coriolis terms against the Python Lagrangian)."""
    a = Arm(arm, {"disturbance": "none", "dq0[1]": 1.5, "dq0[2]": -2.0})
    try:
        e0 = a.outputs()["energy"]
        rows = a.run(1e-3, 3000, torque=lambda t: (0.0, 0.0))
    finally:
        a.close()
    x0 = [0.7, -0.1, 1.5, -2.0]
    assert abs(e0 - energy(x0, TRUE)) < 1e-12 * abs(energy(x0, TRUE))
    for r in rows[::100]:
        assert abs(r[8] - energy(r[4:8], TRUE)) < 1e-10 * abs(e0)
    drift = np.max(np.abs(rows[:, 8] - e0)) / abs(e0)
    assert drift < 1e-9, f"relative energy drift {drift:.3e}"


# ----- noise --------------------------------------------------------------------------------

NOISY = {"noise_q": 1e-3, "noise_dq": 2e-2, "seed": 12345}


def noisy_run(arm, params, n=5000, h=1e-3):
    a = Arm(arm, params)
    try:
        first = a.outputs()
        rows = a.run(h, n, torque=lambda t: (20.0, 5.0))
    finally:
        a.close()
    return first, rows


def test_noise_amplitude_and_mean(arm):
    first, rows = noisy_run(arm, NOISY)
    n = len(rows)
    for j, amp in [(0, 1e-3), (1, 1e-3), (2, 2e-2), (3, 2e-2)]:
        e = rows[:, j] - rows[:, j + 4]
        # Within the amplitude (up to the rounding of true + noise), and filling it.
        assert np.max(np.abs(e)) <= amp * (1 + 1e-9)
        assert np.max(e) > 0.99 * amp and np.min(e) < -0.99 * amp
        # Mean ~0 (5 standard errors of a uniform on [-a, a]) and variance a²/3.
        assert abs(np.mean(e)) < 5 * amp / math.sqrt(3 * n), f"output {j}: mean {np.mean(e):.3e}"
        assert abs(np.var(e) / (amp**2 / 3) - 1) < 0.05, f"output {j}: var {np.var(e):.3e}"
    # The first sample is drawn at initialization.
    assert first["q[1]"] != first["q_true[1]"] and first["q_true[1]"] == 0.7
    # The two joints' noises are not the same draws.
    assert not np.array_equal(rows[:, 0] - rows[:, 4], rows[:, 1] - rows[:, 5])


def test_same_seed_same_outputs(arm):
    _, a = noisy_run(arm, NOISY, n=500)
    _, b = noisy_run(arm, NOISY, n=500)
    _, c = noisy_run(arm, {**NOISY, "seed": 54321}, n=500)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, :4], c[:, :4])
    # The noise never touches the true motion.
    np.testing.assert_array_equal(a[:, 4:], c[:, 4:])
    _, clean = noisy_run(arm, {}, n=500)
    np.testing.assert_array_equal(a[:, 4:], clean[:, 4:])


@pytest.mark.parametrize("integrator", ["rk4", "dopri54"])
def test_rollback_reproduces_noisy_outputs(arm, integrator):
    a = Arm(arm, {**NOISY, "integrator": integrator})
    try:
        a.run(1e-3, 100)
        state = a.fmu.getFMUstate()
        t_saved = a.t
        first = a.run(1e-3, 200)
        a.fmu.setFMUstate(state)
        a.t = t_saved
        second = a.run(1e-3, 200)
        a.fmu.freeFMUstate(state)
    finally:
        a.close()
    np.testing.assert_array_equal(first, second)


# ----- failures -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, value",
    [
        ("m1", 0.0),
        ("m2", -1.5),
        ("l1", 0.0),
        ("l2", -0.8),
        ("J1", 0.0),
        ("J2", -5.0),
        ("max_step", 0.0),
        ("dopri_max_step", -1e-3),
        ("noise_q", -1e-3),
    ],
)
def test_bad_parameters_are_rejected_with_a_logged_reason(arm, capfd, name, value):
    a = Arm(arm, {name: value}, initialize=False)
    try:
        with pytest.raises(FMICallException):
            a.fmu.exitInitializationMode()
    finally:
        a.fmu.freeInstance()
    log = capfd.readouterr().out
    assert f"{name} = " in log and "invalid" in log, log


def test_non_finite_state_fails_the_step_and_keeps_the_state(arm, capfd):
    a = Arm(arm, {})
    try:
        a.step(1e-3, (0.0, 0.0))
        before = a.outputs()
        with pytest.raises(FMICallException):
            a.step(1.0, (1e300, 1e300))
        log = capfd.readouterr().out
        assert "at t = " in log and "non-finite" in log, log
        # The outputs are those of the last good communication point, not garbage.
        assert a.outputs() == before
        assert all(math.isfinite(v) for v in before.values())
    finally:
        a.fmu.freeInstance()
