"""The Rust rigid-body dynamics against Pinocchio, built from the same URDF.

For every shipped robot, the paper's 2-link arm and random chains (1 to 8 revolute and
prismatic joints with random geometry, masses and inertias that satisfy the triangle
inequality, fixed joints between some bodies), at 100 random states each: ``M`` (both the one
``terms_with`` and ``mass_and_bias`` share and the standalone ``Chain::crba``), ``C q̇``, ``G``,
inverse dynamics (RNEA) and forward dynamics (ABA) agree to 1e-10, relative to the largest
entry of Pinocchio's value.

The Rust side is ``examples/rigid_body_eval.rs`` (built here with cargo); its ``urdf``
command writes the description as URDF, and the armature and gravity (which URDF cannot
hold) are set on Pinocchio's model from its ``info`` command.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import info, pinocchio_model, random_chain_urdf, rel, rigid_body_eval, run

TOL = 1e-10
STATES = 100
BUILTINS = ["puma560", "panda", "ur5", "two_link"]


@pytest.fixture(scope="module")
def exe() -> Path:
    return rigid_body_eval()


def compare(exe: Path, args: list[str], seed: int) -> dict[str, float]:
    """Largest relative error of each quantity over STATES random states."""
    model = pinocchio_model(exe, args)
    data = model.createData()
    n = model.nv
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (STATES, n))
    dq = rng.uniform(-2.0, 2.0, (STATES, n))
    ddq = rng.uniform(-5.0, 5.0, (STATES, n))
    tau = rng.uniform(-20.0, 20.0, (STATES, n))
    stdin = (
        "\n".join(" ".join(repr(float(x)) for x in np.concatenate(row)) for row in zip(q, dq, ddq, tau, strict=True))
        + "\n"
    )
    rows = [np.array([float(x) for x in line.split()]) for line in run(exe, ["eval", *args], stdin).splitlines()]
    assert len(rows) == STATES
    q_stdin = "\n".join(" ".join(repr(float(x)) for x in row) for row in q) + "\n"
    m_crba = [np.array([float(x) for x in line.split()]) for line in run(exe, ["crba", *args], q_stdin).splitlines()]
    assert len(m_crba) == STATES
    worst = {"M": 0.0, "M (crba)": 0.0, "C dq": 0.0, "G": 0.0, "RNEA": 0.0, "ABA": 0.0}
    for k, r in enumerate(rows):
        m_r = r[: n * n].reshape(n, n)
        c_r = r[n * n : 2 * n * n].reshape(n, n)
        g_r, id_r, fd_r = r[2 * n * n :].reshape(3, n)
        m_p = pin.crba(model, data, q[k]).copy()
        m_p = np.triu(m_p) + np.triu(m_p, 1).T
        g_p = pin.computeGeneralizedGravity(model, data, q[k]).copy()
        cdq_p = pin.nonLinearEffects(model, data, q[k], dq[k]) - g_p
        id_p = pin.rnea(model, data, q[k], dq[k], ddq[k]).copy()
        fd_p = pin.aba(model, data, q[k], dq[k], tau[k]).copy()
        for key, a, b in [
            ("M", m_r, m_p),
            ("M (crba)", m_crba[k].reshape(n, n), m_p),
            ("C dq", c_r @ dq[k], cdq_p),
            ("G", g_r, g_p),
            ("RNEA", id_r, id_p),
            ("ABA", fd_r, fd_p),
        ]:
            worst[key] = max(worst[key], rel(a, b))
    return worst


@pytest.mark.parametrize("name", BUILTINS)
def test_shipped_robot_agrees_with_pinocchio(exe: Path, name: str) -> None:
    worst = compare(exe, [f"builtin:{name}"], seed=zlib.crc32(name.encode()))
    print(f"{name}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < TOL, f"{name}: {key} differs from Pinocchio by {err:.3e} (relative)"


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("variant", range(3))
def test_random_chain_agrees_with_pinocchio(exe: Path, tmp_path: Path, n: int, variant: int) -> None:
    rng = np.random.default_rng(1000 * n + variant)
    path = tmp_path / f"chain{n}_{variant}.urdf"
    path.write_text(random_chain_urdf(rng, n))
    armature = ",".join(repr(float(x)) for x in rng.uniform(0.0, 0.5, n))
    args = [str(path), "--armature", armature, "--gravity", "0.3,-1.2,-9.7"]
    worst = compare(exe, args, seed=n + 17 * variant)
    print(f"chain n={n} #{variant}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < TOL, f"n={n}: {key} differs from Pinocchio by {err:.3e} (relative)"


def test_the_comparison_can_fail(exe: Path, tmp_path: Path) -> None:
    """A changed mass on one side is seen: the check is not vacuous."""
    rng = np.random.default_rng(7)
    text = random_chain_urdf(rng, 3)
    path = tmp_path / "chain.urdf"
    path.write_text(text)
    model = pin.buildModelFromXML(run(exe, ["urdf", str(path)]))
    model.gravity.linear = info(exe, [str(path)])["gravity"]
    model.inertias[2].mass *= 1.001
    data = model.createData()
    q = rng.uniform(-1, 1, 3)
    row = " ".join(repr(float(x)) for x in np.concatenate([q, np.zeros(9)]))
    r = np.array([float(x) for x in run(exe, ["eval", str(path)], row + "\n").split()])
    assert rel(r[18:21], pin.computeGeneralizedGravity(model, data, q)) > 1e-5


FK_TOL = 1e-12
POSTURES = 100


def tool_frame_worst(exe: Path, args: list[str], seed: int, urdf_args: list[str] | None = None) -> dict[str, float]:
    """Largest error of the tool frame's position (m), rotation and Jacobian against
    Pinocchio's ``framesForwardKinematics`` and ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED)
    at POSTURES random postures; the URDF (of ``urdf_args``, by default ``args``) carries the
    tool as a fixed link."""
    model = pin.buildModelFromXML(run(exe, ["urdf", *(urdf_args or args)]))
    data = model.createData()
    name = run(exe, ["tool", *args]).strip()
    link = name if model.existFrame(name) else f"{name}_tool"
    if not model.existFrame(link):
        link = f"link{model.nv}"
    frame = model.getFrameId(link)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (POSTURES, model.nv))
    stdin = "\n".join(" ".join(repr(float(x)) for x in row) for row in q) + "\n"
    rows = [np.array([float(x) for x in line.split()]) for line in run(exe, ["fk", *args], stdin).splitlines()]
    assert len(rows) == POSTURES
    worst = {"position": 0.0, "rotation": 0.0, "jacobian": 0.0}
    for k, r in enumerate(rows):
        pin.framesForwardKinematics(model, data, q[k])
        pose = data.oMf[frame]
        jac = pin.computeFrameJacobian(model, data, q[k], frame, pin.LOCAL_WORLD_ALIGNED).reshape(6, -1)
        worst["position"] = max(worst["position"], float(np.max(np.abs(r[:3] - pose.translation))))
        worst["rotation"] = max(worst["rotation"], float(np.max(np.abs(r[3:12].reshape(3, 3) - pose.rotation))))
        worst["jacobian"] = max(worst["jacobian"], float(np.max(np.abs(r[12:].reshape(6, -1) - jac))))
    return worst


def check_tool(worst: dict[str, float], what: str) -> None:
    print(f"{what}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < FK_TOL, f"{what}: tool {key} differs from Pinocchio by {err:.3e}"


@pytest.mark.parametrize("name", BUILTINS)
def test_shipped_robot_tool_frame_agrees_with_pinocchio(exe: Path, name: str) -> None:
    check_tool(tool_frame_worst(exe, [f"builtin:{name}"], seed=zlib.crc32(name.encode()) + 1), name)


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("variant", range(3))
def test_random_chain_tool_frame_agrees_with_pinocchio(exe: Path, tmp_path: Path, n: int, variant: int) -> None:
    rng = np.random.default_rng(1000 * n + variant)
    path = tmp_path / f"chain{n}_{variant}.urdf"
    path.write_text(random_chain_urdf(rng, n))
    tool = rng.uniform(-0.3, 0.3, 3).tolist() + rng.uniform(-3.0, 3.0, 3).tolist()
    args = [str(path), "--tool", ",".join(repr(float(x)) for x in tool)]
    check_tool(tool_frame_worst(exe, args, seed=n + 31 * variant), f"chain n={n} #{variant}")


def test_the_tool_frame_comparison_can_fail(exe: Path) -> None:
    """A tool placed 1 µm off on the Rust side is seen."""
    worst = tool_frame_worst(
        exe, ["builtin:panda", "--tool", "0,0,0.107001,0,0,0"], seed=3, urdf_args=["builtin:panda"]
    )
    assert worst["position"] > 1e-7
