"""MuJoCo beside our Panda plant, at the same accuracy, in one run (issue 26, item 1).

Run by ``benches/pinocchio/compare.sh`` (which installs ``benches/requirements.txt``, the
``mujoco`` wheel, into the venv and builds the two examples); alone::

    cargo build --release --example rigid_body_eval --example plant_cost
    .venv/bin/python -m pip install -r benches/requirements.txt
    .venv/bin/python benches/pinocchio/mujoco_panda.py

The model: the Panda as ``examples/rigid_body_eval.rs urdf builtin:panda`` writes it, loaded
by each (MuJoCo's own URDF import, Pinocchio's ``buildModelFromXML``, our description), with
the description's gravity. What differs and how it is matched: the description's armature and
viscous friction are zero for the Panda (so MuJoCo's ``dof_armature`` and ``dof_damping`` are
set to zero too); its Coulomb friction is set to zero everywhere (MuJoCo's ``frictionloss``
is a constraint, not our ``f_c tanh(q'/v_s)`` law, and Pinocchio's ABA has none); MuJoCo's
contacts, joint limits and every other constraint are disabled (``mjDSBL_CONSTRAINT``); there
are no geoms or meshes. The three models' accelerations are checked equal at one state first.

The benchmark motion: at rest at ``q0_i = 0.3 - 0.1 i`` rad, the torque
``tau_i = g_i(q0) + 0.1 tau_max_i sin(2 t_k + i)`` held over each 1 ms step ``k`` for 1 s (the
torques of ``benches/robot_plant.rs``, as ``examples/plant_cost.rs`` prints them, fed
unchanged to every simulator). Reference: Pinocchio's ABA integrated by scipy's DOP853,
``rtol = atol = 1e-12``, restarted at every 1 ms step (the torque jumps there). Accuracy: the
largest ``|q - q_ref|`` over the 1000 communication points, rad. Cost: CPU time of the thread
per simulated millisecond (MuJoCo: ``mj_step(m, d, nstep)`` once per millisecond from Python,
so one Python call per ms is included; its size is printed), median of 3 runs (ours: of 21).
MuJoCo's default (Euler, 2 ms) steps past the 1 ms communication points: it is run with the
torque held over its 2 ms steps and compared at the even milliseconds against a reference
with the same 2 ms hold.
"""

from __future__ import annotations

import statistics
import subprocess
import time

import mujoco
import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

EVAL = "target/release/examples/rigid_body_eval"
COST = "target/release/examples/plant_cost"
N = 7
H = 1e-3
STEPS = 1000
GOAL = 1e-6


def run(*cmd: str) -> str:
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def ours(*spec: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Our plant's torques, trajectory and cost per step (ns) for one integrator setting."""
    taus, qs, ns = [], [], float("nan")
    for line in run(COST, *spec).splitlines():
        w = line.split()
        if w[0] == "tau":
            taus.append([float(x) for x in w[2:]])
        elif w[0] == "q":
            qs.append([float(x) for x in w[2:]])
        elif w[0] == "ns_per_step":
            ns = float(w[1])
    return np.array(taus), np.array(qs), ns


def reference(model: pin.Model, q0: np.ndarray, taus: np.ndarray, hold: int) -> np.ndarray:
    """q at every `hold`-th millisecond, the torque of each such step held over `hold` ms."""
    data = model.createData()
    x = np.concatenate([q0, np.zeros(N)])
    out = []
    for j in range(STEPS // hold):
        tau = taus[j * hold]

        def f(_t: float, x: np.ndarray, tau: np.ndarray = tau) -> np.ndarray:
            return np.concatenate([x[N:], pin.aba(model, data, x[:N], x[N:], tau)])

        t0 = j * hold * H
        sol = solve_ivp(f, (t0, t0 + hold * H), x, method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        out.append(x[:N].copy())
    return np.array(out)


def mujoco_model(urdf: str, gravity: np.ndarray) -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_string(urdf)
    m.opt.gravity[:] = gravity
    m.dof_armature[:] = 0.0
    m.dof_damping[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return m


def mujoco_run(
    m: mujoco.MjModel, q0: np.ndarray, taus: np.ndarray, integrator: int, dt: float
) -> tuple[np.ndarray, float]:
    """MuJoCo's q at each communication point (every max(dt, 1 ms)) and CPU ns per simulated ms."""
    m.opt.integrator = integrator
    m.opt.timestep = dt
    d = mujoco.MjData(m)
    if dt >= H:
        hold, nstep = round(dt / H), 1
    else:
        hold, nstep = 1, round(H / dt)
    times = []
    for _ in range(3):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q0
        out = np.empty((STEPS // hold, N))
        t0 = time.thread_time_ns()
        for j in range(STEPS // hold):
            d.qfrc_applied[:] = taus[j * hold]
            mujoco.mj_step(m, d, nstep)
            out[j] = d.qpos
        times.append((time.thread_time_ns() - t0) / STEPS)
    return out, statistics.median(times)


def python_overhead(taus: np.ndarray) -> float:
    """CPU ns per ms of the Python around mj_step: the same loop with a no-op call."""
    d = np.zeros(N)
    q = np.zeros(N)
    out = np.empty((STEPS, N))
    t0 = time.thread_time_ns()
    for j in range(STEPS):
        d[:] = taus[j]
        abs(1.0)
        out[j] = q
    return (time.thread_time_ns() - t0) / STEPS


def main() -> None:
    urdf = run(EVAL, "urdf", "builtin:panda")
    info = {
        w[0]: np.array([float(x) for x in w[1:]])
        for w in (line.split() for line in run(EVAL, "info", "builtin:panda").splitlines())
    }
    gravity = info["gravity"]
    model = pin.buildModelFromXML(urdf)
    model.gravity.linear = gravity
    model.armature = np.zeros(N)

    taus, q_default, ns_default = ours("rk4", "1e-4")
    q0 = np.array([0.3 - 0.1 * i for i in range(N)])
    m = mujoco_model(urdf, gravity)
    print(f"MuJoCo {mujoco.__version__}, Pinocchio {pin.__version__}")

    # The same model: accelerations at one state.
    rng = np.random.default_rng(7)
    q, v, tau = (rng.uniform(-2, 2, N) for _ in range(3))
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, tau
    mujoco.mj_forward(m, d)
    a_pin = pin.aba(model, model.createData(), q, v, tau)
    print(f"same model: max |qacc_MuJoCo - ABA_Pinocchio| = {np.abs(d.qacc - a_pin).max():.1e} rad/s^2")

    ref1 = reference(model, q0, taus, 1)
    ref2 = reference(model, q0, taus, 2)
    print(f"motion: max |q(t) - q0| over 1 s = {np.abs(ref1 - q0).max():.2f} rad")
    print(f"Python around mj_step, per ms: {python_overhead(taus) / 1e3:.2f} us (included below)")

    rows: list[tuple[str, str, str, float, float]] = []

    def err(q: np.ndarray, ref: np.ndarray) -> float:
        return float(np.abs(q - ref).max())

    euler, rk4 = int(mujoco.mjtIntegrator.mjINT_EULER), int(mujoco.mjtIntegrator.mjINT_RK4)
    q, ns = mujoco_run(m, q0, taus, euler, 0.002)
    rows.append(("MuJoCo", "Euler (default)", "2 ms (default)", err(q, ref2), ns))
    for name, integ, ks in [
        ("Euler", euler, [1, 10, 100, 1000]),
        ("RK4", rk4, [1, 2, 4, 10, 20, 40]),
    ]:
        for k in ks:
            q, ns = mujoco_run(m, q0, taus, integ, H / k)
            rows.append(("MuJoCo", name, f"{1 / k:g} ms", err(q, ref1), ns))
            if rows[-1][3] <= GOAL:
                break
    rows.append(("ours", "rk4 (the 2-link plant's default)", "0.1 ms", err(q_default, ref1), ns_default))
    for spec in [
        ("rk4", "1e-3"),
        ("rk4", "5e-4"),
        ("rk4", "2.5e-4"),
        ("rk4", "5e-5"),
        ("dopri54", "1e-8", "1e-10", "1e-3"),
        ("dopri54", "3e-9", "3e-11", "1e-3"),
        ("dopri54", "1e-10", "1e-12", "1e-3"),
    ]:
        _, q, ns = ours(*spec)
        setting = f"{float(spec[1]) * 1e3:g} ms" if spec[0] == "rk4" else f"rtol {spec[1]}, atol {spec[2]}"
        # The robot plants' default (ROBOT_INTEGRATOR_DEFAULT, src/plant/robot.rs).
        method = "dopri54 (default)" if spec == ("dopri54", "3e-9", "3e-11", "1e-3") else spec[0]
        rows.append(("ours", method, setting, err(q, ref1), ns))

    print()
    print("| simulator | integrator | step / tolerance | max abs(q - q_ref), 1 s (rad) | CPU per simulated ms (us) |")
    print("|---|---|---|---:|---:|")
    for sim, method, setting, e, ns in rows:
        print(f"| {sim} | {method} | {setting} | {e:.1e} | {ns / 1e3:.1f} |")
    print()
    best: dict[str, tuple[str, float]] = {}
    for sim, method, setting, e, ns in rows:
        if e <= GOAL and (sim not in best or ns < best[sim][1]):
            best[sim] = (f"{method}, {setting}", ns)
    for sim in ["MuJoCo", "ours"]:
        if sim in best:
            print(f"cheapest at <= {GOAL:g} rad: {sim}: {best[sim][0]}, {best[sim][1] / 1e3:.1f} us per ms")
        else:
            print(f"cheapest at <= {GOAL:g} rad: {sim}: none of the settings tried")
    if "MuJoCo" in best and "ours" in best:
        print(f"ours / MuJoCo at that accuracy: {best['ours'][1] / best['MuJoCo'][1]:.2f}x")


if __name__ == "__main__":
    main()
