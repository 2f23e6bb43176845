"""Public URDFs built as a user brings them (docs/robots.md, "Bring your own arm").

From the ``example-robot-data`` wheel (installed by requirements.txt; its files lie under
``cmeel.prefix/share/example-robot-data/robots/`` in site-packages): the UR5, the Kinova
arm, the xArm7, the Panda with its hand (``--tip panda_hand_tcp``: the fingers, one of them a
mimic joint, are merged as payload) and the Z1 arm on the B1 quadruped (``--base link00
--tip gripperStator``). Each is built with ``./build-fmu.sh --robot`` into ``dist/<Name>/``
(the wall time is printed), held against Pinocchio reading the *original* URDF with every
joint off the chain locked at zero (``buildReducedModel``: the same chain, the branches merged),
and its closed-loop SSP runs in ``fmpy.ssp`` and tracks.
"""

from __future__ import annotations

import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fmpy import read_model_description

from astsmc_harness.core.crosscheck import run_fmpy

REPO = Path(__file__).resolve().parents[2]
TOL = 1e-10
STATES = 100

# name in dist/ -> (file below robots/, build options)
ARMS = {
    "ErdUR5": ("ur_description/urdf/ur5_robot.urdf", []),
    "ErdKinova": ("kinova_description/robots/kinova.urdf", []),
    "ErdXarm7": ("xarm_description/urdf/xarm7.urdf", []),
    "ErdPandaHand": ("panda_description/urdf/panda.urdf", ["--tip", "panda_hand_tcp"]),
    "ErdB1Z1": ("b1_description/urdf/b1-z1.urdf", ["--base", "link00", "--tip", "gripperStator"]),
}


def robots_folder() -> Path:
    for p in map(Path, sys.path):
        d = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    pytest.fail("example-robot-data is not installed (requirements.txt pins it)", pytrace=False)


@pytest.fixture(scope="module")
def built(dist: Path) -> dict[str, Path]:
    """Each arm built with ./build-fmu.sh --robot; the folders by name."""
    root = robots_folder()
    folders = {}
    for name, (file, options) in ARMS.items():
        t0 = time.perf_counter()
        out = subprocess.run(
            ["./build-fmu.sh", "--robot", str(root / file), "--name", name, *options],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=False,
        )
        assert out.returncode == 0, out.stdout + out.stderr
        print(f"{name}: ./build-fmu.sh --robot {file} {' '.join(options)}: {time.perf_counter() - t0:.1f} s wall")
        folders[name] = dist / name
    return folders


@pytest.fixture(scope="module")
def exe() -> Path:
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "rigid_body_eval"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "examples" / "rigid_body_eval"


def chain_joints(file: Path, options: list[str]) -> list[str]:
    out = subprocess.run(
        [str(REPO / "target" / "release" / "fmu-meta"), "check", str(file), *options],
        capture_output=True,
        text=True,
        check=True,
    )
    return out.stdout.split()


def reduced_pinocchio(file: Path, joints: list[str], options: list[str]) -> tuple[pin.Model, list[int]]:
    """Pinocchio's model of the URDF, every joint off the chain locked at zero; with the
    gravity of our base frame (the --base link's) expressed in Pinocchio's root frame."""
    full = pin.buildModelFromUrdf(str(file))
    lock = [full.getJointId(n) for n in full.names[1:] if n not in joints]
    q0 = np.zeros(full.nq)
    for j in range(1, full.njoints):
        if full.joints[j].nq == 2:  # a continuous joint: (cos, sin)
            q0[full.joints[j].idx_q] = 1.0
    model = pin.buildReducedModel(full, lock, q0)
    assert [model.names[j] for j in range(1, model.njoints)] == joints
    base = options[options.index("--base") + 1] if "--base" in options else None
    if base is not None:
        data = full.createData()
        pin.framesForwardKinematics(full, data, q0)
        rotation = data.oMf[full.getFrameId(base)].rotation
        model.gravity.linear = rotation @ np.array([0.0, 0.0, -9.81])
    return model, [model.joints[j].nq for j in range(1, model.njoints)]


def to_pinocchio_q(q: np.ndarray, nqs: list[int]) -> np.ndarray:
    out = []
    for x, nq in zip(q, nqs, strict=True):
        out += [np.cos(x), np.sin(x)] if nq == 2 else [x]
    return np.array(out)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale) if scale > 1e-12 else float(np.max(np.abs(a - b)))


@pytest.mark.parametrize("name", ARMS)
def test_the_chain_agrees_with_pinocchio_on_the_original_urdf(built, exe, name):
    file, options = ARMS[name]
    path = robots_folder() / file
    joints = chain_joints(path, options)
    model, nqs = reduced_pinocchio(path, joints, options)
    data = model.createData()
    n = model.nv
    rng = np.random.default_rng(len(name))
    q, dq = rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-2.0, 2.0, (STATES, n))
    ddq, tau = rng.uniform(-5.0, 5.0, (STATES, n)), rng.uniform(-20.0, 20.0, (STATES, n))
    stdin = "".join(
        " ".join(repr(float(x)) for x in np.concatenate(row)) + "\n" for row in zip(q, dq, ddq, tau, strict=True)
    )
    out = subprocess.run(
        [str(exe), "eval", str(path), *options], input=stdin, capture_output=True, text=True, check=True
    ).stdout
    rows = [np.array([float(x) for x in line.split()]) for line in out.splitlines()]
    assert len(rows) == STATES
    worst = {"M": 0.0, "RNEA": 0.0, "ABA": 0.0}
    for k, r in enumerate(rows):
        qp = to_pinocchio_q(q[k], nqs)
        m_p = pin.crba(model, data, qp).copy()
        m_p = np.triu(m_p) + np.triu(m_p, 1).T
        id_r, fd_r = r[2 * n * n + n :].reshape(2, n)
        worst["M"] = max(worst["M"], rel(r[: n * n].reshape(n, n), m_p))
        worst["RNEA"] = max(worst["RNEA"], rel(id_r, pin.rnea(model, data, qp, dq[k], ddq[k])))
        worst["ABA"] = max(worst["ABA"], rel(fd_r, pin.aba(model, data, qp, dq[k], tau[k])))
    print(f"{name}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key, err in worst.items():
        assert err < TOL, f"{name}: {key} differs from Pinocchio by {err:.3e} (relative)"


@pytest.mark.parametrize("name", ARMS)
def test_the_fmus_name_the_urdf_joints(built, name):
    file, options = ARMS[name]
    joints = chain_joints(robots_folder() / file, options)
    plant = next(built[name].glob("*Arm.fmu"))
    md = read_model_description(str(plant))
    desc = {v.name: v.description for v in md.modelVariables}
    for i, j in enumerate(joints, start=1):
        assert desc[f"q[{i}]"] == f"Measured angle of joint {j} (true + noise)", desc[f"q[{i}]"]
    with zipfile.ZipFile(plant) as z:
        manifest = z.read("resources/astsmc-model.cfg").decode()
    assert f"joints = {' '.join(joints)}" in manifest.splitlines()


@pytest.mark.parametrize("name", ARMS)
def test_the_closed_loop_ssp_runs_in_fmpy_and_tracks(built, name):
    """The archive's own experiment (10 s at 1 ms) in fmpy.ssp: the default reference starts
    0.5 rad from the arm on every other joint; at the end every joint is within a fifth of
    that. (Table 1's gains, tuned for the paper's 2-link arm, are slow on light wrists: the
    xArm7's joint 7 is still 0.05 rad off after 8 s.)"""
    ssp = built[name] / "closed-loop.ssp"
    n = len(chain_joints(robots_folder() / ARMS[name][0], ARMS[name][1]))
    out, wall = run_fmpy(ssp, 10.0, 1e-3)
    err = np.abs(np.array([out[f"Controller.e[{i}]"] for i in range(1, n + 1)]))
    first, last = err[:, :200].max(), err[:, -2000:].max(axis=1)
    print(f"{name}: |e| max {first:.3g} rad in the first 0.2 s; per joint in the last 2 s {np.round(last, 4)} rad")
    print(f"{name}: fmpy.ssp ran 10 s in {wall:.1f} s wall")
    assert np.isfinite(err).all()
    assert first > 0.4
    assert (last < 0.1).all()


@pytest.mark.parametrize("name", ["ErdPandaHand"])
def test_a_first_run_is_the_clean_model(built, name):
    """No disturbance and no noise unless asked for: the plant's defaults. (The disturbance is
    switched by its scale, a Real, not by the Enumeration `disturbance`: libcosim drops FMI 2
    Enumeration variables, so a scenario could not switch it on there.)"""
    md = read_model_description(str(next(built[name].glob("*Arm.fmu"))))
    var = {v.name: v for v in md.modelVariables}
    assert float(var["disturbance_scale"].start) == 0.0
    assert float(var["noise_q"].start) == 0.0
    assert float(var["noise_dq"].start) == 0.0
