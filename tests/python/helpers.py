"""Helpers of the Python tests: made-up closed-loop results for the figure tests (known shapes,
no FMU run), the record of a tuning's trials, and the rigid-body evaluation tool
(examples/rigid_body_eval.rs) with the Pinocchio model of the same description and random
chains, for the comparisons with Pinocchio."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from astsmc_harness.core.results import SimulationResult

if TYPE_CHECKING:
    import pinocchio as pin

REPO = Path(__file__).resolve().parents[2]


def synthetic_run(
    joints: int, chatter: float, seed: int, *, settle: float, q_noise: float, s_noise: float | None = None
) -> SimulationResult:
    """``joints`` joints, 2 s at 1 ms: q tracks a sine reference but for a decaying offset
    ``settle``·e^(-3t) and noise of ``q_noise``; the torque is smooth plus a ±``chatter`` square
    wave. With ``s_noise``, also the surface s (decaying, plus noise of ``s_noise``) and L."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, 2.001, 1e-3)
    cols = {"time": t}
    for j in range(1, joints + 1):
        ref = 0.5 * np.sin(t + j)
        cols[f"Trajectory.q_ref[{j}]"] = ref
        cols[f"Plant.q_true[{j}]"] = ref + settle * np.exp(-3 * t) + q_noise * rng.standard_normal(t.size)
        cols[f"Controller.tau[{j}]"] = 10 * np.sin(t) + chatter * np.where(np.arange(t.size) % 2, 1.0, -1.0)
        if s_noise is not None:
            cols[f"Controller.s[{j}]"] = 0.1 * np.exp(-t) + s_noise * np.abs(rng.standard_normal(t.size))
    if s_noise is not None:
        cols["Controller.L"] = 1 + t
    return SimulationResult(cols, {})


def trial_record(trials) -> list:
    """What identifies a tuning's trials: number, state, cost, parameters and margin of (11)."""
    from astsmc_harness.studies.tuning import result_of

    return [(t.number, t.state.name, t.value, dict(t.params), result_of(t).get("condition_margin")) for t in trials]


def tune_cut_in_second_batch(monkeypatch, ts, out, fmu_dir) -> None:
    """Tune ``ts`` into ``out`` with Ctrl-C during the second batch of trials (it must stop there)."""
    import pytest

    from astsmc_harness.studies.tuning import search as tune_search

    real = tune_search._evaluate_batch
    calls = {"n": 0}

    def cut_in_the_second_batch(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_search, "_evaluate_batch", cut_in_the_second_batch)
    with pytest.raises(KeyboardInterrupt):
        tune_search.tune(ts, out, serial=True, fmu_dir=fmu_dir, progress=False)
    monkeypatch.setattr(tune_search, "_evaluate_batch", real)


def rigid_body_eval() -> Path:
    """The evaluation tool, built (release) with cargo."""
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "rigid_body_eval"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "examples" / "rigid_body_eval"


def run(exe: Path, args: list[str], stdin: str = "") -> str:
    p = subprocess.run([str(exe), *args], input=stdin, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def info(exe: Path, args: list[str]) -> dict[str, np.ndarray]:
    """The tool's ``info``: dof, gravity, armature, viscous, coulomb, effort."""
    out = {}
    for line in run(exe, ["info", *args]).splitlines():
        key, *vals = line.split()
        out[key] = np.array([float(v) for v in vals])
    return out


def pinocchio_model(exe: Path, args: list[str]) -> pin.Model:
    """Pinocchio's model of the description ``args`` names, with its gravity and armature."""
    import pinocchio as pin

    model = pin.buildModelFromXML(run(exe, ["urdf", *args]))
    meta = info(exe, args)
    assert model.nq == model.nv == int(meta["dof"][0])
    model.gravity.linear = meta["gravity"]
    model.armature = meta["armature"]
    return model


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to the largest entry of ``b`` (absolute when ``b`` is ~0)."""
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale) if scale > 1e-12 else float(np.max(np.abs(a - b)))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    qr, r = np.linalg.qr(rng.normal(size=(3, 3)))
    qr = qr * np.sign(np.diag(r))
    return qr if np.linalg.det(qr) > 0 else -qr


def random_chain_urdf(rng: np.random.Generator, n: int) -> str:
    """A serial chain of n moving joints; every other body carries a fixed child link."""

    def v3(scale: float) -> str:
        return " ".join(repr(float(x)) for x in rng.uniform(-scale, scale, 3))

    def inertial() -> str:
        a, b, c = rng.uniform(0.0, 1.0, 3)
        moments = 0.1 * np.array([b + c, a + c, a + b])  # triangle inequality holds
        rot = random_rotation(rng)
        i = rot @ np.diag(moments) @ rot.T
        return (
            f'<inertial><origin xyz="{v3(0.3)}" rpy="{v3(3.0)}"/>'
            f'<mass value="{float(rng.uniform(0.1, 5.0))!r}"/>'
            f'<inertia ixx="{float(i[0, 0])!r}" ixy="{float(i[0, 1])!r}" ixz="{float(i[0, 2])!r}" '
            f'iyy="{float(i[1, 1])!r}" iyz="{float(i[1, 2])!r}" izz="{float(i[2, 2])!r}"/></inertial>'
        )

    parts = ['<robot name="random">', '<link name="l0"/>']
    for k in range(1, n + 1):
        kind = "prismatic" if rng.uniform() < 0.3 else "revolute"
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        parts.append(f'<link name="l{k}">{inertial()}</link>')
        parts.append(
            f'<joint name="j{k}" type="{kind}"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{v3(0.5)}" rpy="{v3(3.0)}"/>'
            f'<axis xyz="{" ".join(repr(float(x)) for x in axis)}"/>'
            '<limit lower="-10" upper="10" effort="50" velocity="5"/></joint>'
        )
        if k % 2 == 0:
            parts.append(f'<link name="f{k}">{inertial()}</link>')
            parts.append(
                f'<joint name="fix{k}" type="fixed"><parent link="l{k}"/><child link="f{k}"/>'
                f'<origin xyz="{v3(0.3)}" rpy="{v3(3.0)}"/></joint>'
            )
    parts.append("</robot>")
    return "\n".join(parts)
