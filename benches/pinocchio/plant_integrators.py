"""The robot plants' integrators by accuracy and cost on the benchmark motion (issue 26, item 3).

For each robot and integrator setting, ``examples/plant_cost.rs --motion bench`` prints the
plant's trajectory and its CPU time per 1 ms step; this script sets the trajectory beside a
reference and prints one table::

    cargo build --release --example rigid_body_eval --example plant_cost
    .venv/bin/python benches/pinocchio/plant_integrators.py [--robots panda,puma560,ur5]

The motion (``benches/robot_plant.rs``'s): at rest at ``q0_i = 0.3 - 0.1 i`` rad, the torque
``tau_i = g_i(q0) + 0.1 tau_max_i sin(2 t_k + i)`` held over each 1 ms step for 1 s, the
description's armature and friction (Coulomb regularised, ``f_c tanh(q'/v_s)``) and the
default paper-style disturbance (scale 1, 100 Hz ripple included, a function of time inside
the step). Reference: Pinocchio's ABA on the model of the same description (URDF written by
``examples/rigid_body_eval.rs``, armature and gravity set), the friction and the disturbance
added on the Python side, integrated by SciPy's DOP853 at ``rtol = atol = 1e-12``, restarted
at every 1 ms step (the torque jumps there). Accuracy: the largest ``|q - q_ref|`` over the
1000 communication points, rad. Cost: the median over 21 runs of the thread's CPU time per
step, and the right-hand-side evaluations per step. The goal: at most 1e-8 rad at the least
cost.
"""

from __future__ import annotations

import argparse
import subprocess

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

EVAL = "target/release/examples/rigid_body_eval"
COST = "target/release/examples/plant_cost"
H = 1e-3
GOAL = 1e-8

SETTINGS: list[tuple[str, ...]] = [
    ("rk4", "1e-4"),
    ("rk4", "5e-5"),
    ("dopri54", "1e-8", "1e-10", "1e-3"),
    ("dopri54", "1e-9", "1e-11", "1e-3"),
    ("dopri54", "1e-10", "1e-12", "1e-3"),
]


def run(*cmd: str) -> str:
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def ours(robot: str, spec: tuple[str, ...]) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, float, float]:
    """The plant's parameters, torques, trajectory, evaluations and ns per step."""
    meta: dict[str, np.ndarray] = {}
    taus, qs = [], []
    evals = ns = float("nan")
    for line in run(COST, "--robot", robot, "--motion", "bench", *spec).splitlines():
        w = line.split()
        if w[0] == "tau":
            taus.append([float(x) for x in w[2:]])
        elif w[0] == "q":
            qs.append([float(x) for x in w[2:]])
        elif w[0] == "ns_per_step":
            ns = float(w[1])
        elif w[0] == "evals_per_step":
            evals = float(w[1])
        else:
            meta[w[0]] = np.array([float(x) for x in w[1:]])
    return meta, np.array(taus), np.array(qs), evals, ns


def reference(robot: str, meta: dict[str, np.ndarray], taus: np.ndarray) -> np.ndarray:
    """q after every 1 ms step: Pinocchio's ABA with the plant's friction and disturbance."""
    model = pin.buildModelFromXML(run(EVAL, "urdf", f"builtin:{robot}"))
    info = {
        w[0]: np.array([float(x) for x in w[1:]])
        for w in (line.split() for line in run(EVAL, "info", f"builtin:{robot}").splitlines())
    }
    model.gravity.linear = info["gravity"]
    model.armature = meta["armature"]
    data = model.createData()
    n = model.nv
    b, fc, v_s = meta["viscous"], meta["coulomb"], float(meta["coulomb_velocity"][0])
    scale, amp, freq = float(meta["dist_scale"][0]), meta["dist_amplitude"], meta["dist_frequency"]
    phase, ripple = meta["dist_phase"], meta["dist_ripple"]

    def f(t: float, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        q, dq = x[:n], x[n:]
        dist = scale * (amp * np.sin(freq * t + phase) + ripple * np.sin(200.0 * np.pi * t))
        net = tau + dist - b * dq - fc * np.tanh(dq / v_s)
        return np.concatenate([dq, pin.aba(model, data, q, dq, net)])

    x = np.concatenate([meta["q0"], np.zeros(n)])
    out = []
    for k, tau in enumerate(taus):
        sol = solve_ivp(f, (k * H, (k + 1) * H), x, method="DOP853", rtol=1e-12, atol=1e-12, args=(tau,))
        assert sol.success, sol.message
        x = sol.y[:, -1]
        out.append(x[:n].copy())
    return np.array(out)


def label(spec: tuple[str, ...]) -> str:
    if spec[0] == "dopri54":
        return f"dopri54 rtol {spec[1]}, atol {spec[2]}, max_step {float(spec[3]) * 1e3:g} ms"
    return f"{spec[0]} max_step {float(spec[1]) * 1e3:g} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="panda,puma560,ur5")
    ap.add_argument("--setting", action="append", help="an extra setting, e.g. 'dopri54 1e-9 1e-11 1e-3'")
    args = ap.parse_args()
    settings = SETTINGS + [tuple(s.split()) for s in args.setting or []]
    print(f"Pinocchio {pin.__version__}; reference DOP853 rtol = atol = 1e-12; goal {GOAL:g} rad over 1 s")
    print()
    print("| robot | integrator | max abs(q - q_ref), 1 s (rad) | RHS per 1 ms step | CPU per 1 ms step (us) |")
    print("|---|---|---:|---:|---:|")
    for robot in args.robots.split(","):
        ref = None
        best: tuple[str, float] | None = None
        for spec in settings:
            meta, taus, q, evals, ns = ours(robot, spec)
            if ref is None:
                ref = reference(robot, meta, taus)
            e = float(np.abs(q - ref).max())
            print(f"| {robot} | {label(spec)} | {e:.1e} | {evals:.2f} | {ns / 1e3:.2f} |", flush=True)
            if e <= GOAL and (best is None or ns < best[1]):
                best = (label(spec), ns)
        print(f"| {robot} | cheapest at <= {GOAL:g} rad: {best[0] if best else 'none tried'} | | | |")


if __name__ == "__main__":
    main()
