"""The Rust derivatives of forward dynamics (``Chain::aba_derivatives``) against Pinocchio's
``computeABADerivatives``, built from the same URDF with the same gravity and armature.

For every shipped robot, the paper's 2-link arm and 24 random chains (1 to 8 revolute and
prismatic joints, fixed joints between some bodies; helpers.py's generator, which
test_rigid_body_pinocchio.py uses too), at 100 random states each: ``q̈``, ``∂q̈/∂q``, ``∂q̈/∂q̇`` and
``∂q̈/∂τ = M⁻¹`` agree to 1e-9, relative to the largest entry of Pinocchio's value. Pinocchio
has no joint friction, so the comparison runs with the friction set to zero; the friction
terms (the shipped robots' viscous and regularised Coulomb friction) are checked against
central differences of the Rust ``q̈`` instead.

The Rust side is the ``derivatives`` command of ``examples/rigid_body_eval.rs``.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import info, pinocchio_model, random_chain_urdf, rel, rigid_body_eval, run

TOL = 1e-9
STATES = 100
BUILTINS = ["puma560", "panda", "ur5", "two_link"]
KEYS = ["ddq", "ddq/dq", "ddq/ddq", "Minv"]


@pytest.fixture(scope="module")
def exe() -> Path:
    return rigid_body_eval()


def rust_derivatives(exe: Path, args: list[str], rows: np.ndarray, n: int) -> list[list[np.ndarray]]:
    """[q̈, ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹] per row "q dq tau" of ``rows``."""
    stdin = "\n".join(" ".join(repr(float(x)) for x in row) for row in rows) + "\n"
    out = []
    for line in run(exe, ["derivatives", *args], stdin).splitlines():
        r = np.array([float(x) for x in line.split()])
        assert r.size == n + 3 * n * n
        out.append([r[:n], *(r[n:].reshape(3, n, n))])
    assert len(out) == len(rows)
    return out


def no_friction(n: int) -> list[str]:
    zeros = ",".join(["0"] * n)
    return ["--viscous", zeros, "--coulomb", zeros]


def random_states(rng: np.random.Generator, n: int, count: int) -> np.ndarray:
    q = rng.uniform(-np.pi, np.pi, (count, n))
    dq = rng.uniform(-2.0, 2.0, (count, n))
    tau = rng.uniform(-20.0, 20.0, (count, n))
    return np.hstack([q, dq, tau])


def compare(exe: Path, args: list[str], seed: int) -> dict[str, float]:
    """Largest relative error of each quantity over STATES random states (no friction)."""
    model = pinocchio_model(exe, args)
    data = model.createData()
    n = model.nv
    args = [*args, *no_friction(n)]
    states = random_states(np.random.default_rng(seed), n, STATES)
    worst = dict.fromkeys(KEYS, 0.0)
    for x, ours in zip(states, rust_derivatives(exe, args, states, n), strict=True):
        q, dq, tau = x[:n], x[n : 2 * n], x[2 * n :]
        dq_p, ddq_p, minv_p = (m.copy() for m in pin.computeABADerivatives(model, data, q, dq, tau))
        theirs = [data.ddq.copy(), dq_p, ddq_p, minv_p]
        for key, a, b in zip(KEYS, ours, theirs, strict=True):
            worst[key] = max(worst[key], rel(a, b))
    return worst


def report(label: str, worst: dict[str, float]) -> None:
    print(f"{label}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < TOL, f"{label}: {key} differs from Pinocchio by {err:.3e} (relative)"


@pytest.mark.parametrize("name", BUILTINS)
def test_shipped_robot_derivatives_agree_with_pinocchio(exe: Path, name: str) -> None:
    report(name, compare(exe, [f"builtin:{name}"], seed=zlib.crc32(name.encode()) + 1))


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("variant", range(3))
def test_random_chain_derivatives_agree_with_pinocchio(exe: Path, tmp_path: Path, n: int, variant: int) -> None:
    rng = np.random.default_rng(2000 * n + variant)
    path = tmp_path / f"chain{n}_{variant}.urdf"
    path.write_text(random_chain_urdf(rng, n))
    armature = ",".join(repr(float(x)) for x in rng.uniform(0.0, 0.5, n))
    args = [str(path), "--armature", armature, "--gravity", "0.3,-1.2,-9.7"]
    report(f"chain n={n} #{variant}", compare(exe, args, seed=100 + n + 17 * variant))


def central(f, x: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central differences of ``f`` at ``x``, column j for input j."""
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h * (1.0 + abs(x[j]))
        cols.append((f(x - 2 * e) - f(x + 2 * e) + 8.0 * (f(x + e) - f(x - e))) / (12.0 * e[j]))
    return np.array(cols).T


@pytest.mark.parametrize("name", BUILTINS)
@pytest.mark.parametrize("v_s", [0.1, 0.0])
def test_friction_terms_agree_with_differences(exe: Path, name: str, v_s: float) -> None:
    """With friction (tanh at v_s, or sign at 0), ∂q̈/∂q̇ and ∂q̈/∂q against central
    differences of the Rust q̈; 1e-6 is the differences' accuracy, not the analytic one. The
    PUMA 560 has its own friction; the descriptions of the others have none, so they get
    some (1 N·m·s/rad viscous, 2 N·m Coulomb on every joint)."""
    args = [f"builtin:{name}", "--coulomb-velocity", repr(v_s)]
    n = int(info(exe, args)["dof"][0])
    if name != "puma560":
        args += ["--viscous", ",".join(["1"] * n), "--coulomb", ",".join(["2"] * n)]
    meta = info(exe, args)
    assert np.min(meta["viscous"]) > 0 and np.min(meta["coulomb"]) > 0, "friction on every joint"
    rng = np.random.default_rng(zlib.crc32(name.encode()) + 2)
    states = random_states(rng, n, 10)
    # Some velocities in the steep part of tanh (|q̇| < 2 v_s); none within 1e-3 of 0, where
    # sign jumps and the differences would straddle the jump.
    dq = states[:, n : 2 * n]
    dq[:5] *= 0.05
    dq[:] = np.where(dq < 0, -1.0, 1.0) * np.maximum(np.abs(dq), 1e-3)
    worst = {"ddq/dq": 0.0, "ddq/ddq": 0.0}
    for x, (_, by_q, by_dq, _) in zip(states, rust_derivatives(exe, args, states, n), strict=True):
        q, dq, tau = x[:n], x[n : 2 * n], x[2 * n :]

        def ddq(q: np.ndarray, dq: np.ndarray, tau: np.ndarray = tau) -> np.ndarray:
            return rust_derivatives(exe, args, np.hstack([q, dq, tau])[None, :], n)[0][0]

        fd_q = central(lambda y, dq=dq: ddq(y, dq), q, 1e-4)
        # A step below v_s, so that the differences resolve tanh's curvature.
        fd_dq = central(lambda y, q=q: ddq(q, y), dq, 1e-5)
        worst["ddq/dq"] = max(worst["ddq/dq"], rel(by_q, fd_q))
        worst["ddq/ddq"] = max(worst["ddq/ddq"], rel(by_dq, fd_dq))
    print(f"{name} v_s={v_s}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < 1e-6, f"{name} v_s={v_s}: {key} off the differences by {err:.3e}"


def test_the_comparison_can_fail(exe: Path) -> None:
    """1 % more armature on one joint of Pinocchio's model is seen in M⁻¹ and the derivatives."""
    args = ["builtin:puma560"]
    model = pinocchio_model(exe, args)
    model.armature[3] *= 1.01
    data = model.createData()
    assert model.armature[3] > 0
    states = random_states(np.random.default_rng(5), 6, 1)
    ours = rust_derivatives(exe, [*args, *no_friction(6)], states, 6)[0]
    x = states[0]
    theirs = pin.computeABADerivatives(model, data, x[:6], x[6:12], x[12:])
    assert all(rel(a, b) > 100 * TOL for a, b in zip(ours[1:], theirs, strict=True))
