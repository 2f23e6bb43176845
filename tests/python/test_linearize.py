"""``astsmc linearize``: A = ∂ẋ/∂x and B = ∂ẋ/∂τ of a plant FMU from its directional derivatives.

Checked three ways:

* against Pinocchio 4.1.0's ``computeABADerivatives`` on the model built from the description
  the Panda FMU carries (armature and gravity set, the FMU's friction
  ``F = b q̇ + f_c tanh(q̇ / v_s)`` added), at random postures, velocities and torques: the lower
  blocks ``∂q̈/∂q``, ``∂q̈/∂q̇ − ...`` and ``M⁻¹`` to 1e-9 relative to their largest entry;
* against central differences of the same FMU's ``fmi2GetDerivatives`` (2-link and Panda), to
  the accuracy differencing allows (step 1e-6, relative 1e-6);
* the command line: the files it writes hold the same matrices, it prints the eigenvalues,
  and a wrong number of angles is refused with the counts.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, fmi2EventInfo, fmi2False, fmi2True
from helpers import REPO, pinocchio_model, rel, rigid_body_eval

from astsmc_harness.__main__ import main
from astsmc_harness.core.errors import ScenarioError
from astsmc_harness.core.linearize import linearize, plant_fmu

TOL = 1e-9


@pytest.fixture(scope="module")
def exe() -> Path:
    return rigid_body_eval()


def _fmu(robot: str) -> Path:
    try:
        return plant_fmu(robot, REPO / "dist")
    except ScenarioError as exc:
        pytest.fail(f"{exc} — build it with ./build-fmu.sh", pytrace=False)


def _start(fmu: Path) -> dict[str, float]:
    variables = read_model_description(str(fmu)).modelVariables
    return {v.name: float(v.start) for v in variables if v.start is not None and v.type == "Real"}


def _derivatives(fmu: Path, points: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray]:
    """``ẋ`` of the FMU (Model Exchange, Continuous-Time Mode) at each ``(x, τ)``."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n_tau = sum(1 for v in md.modelVariables if v.name.startswith("tau[") and v.causality == "input")
    tmp = tempfile.mkdtemp(prefix="astsmc_lin_test_")
    try:
        extract(str(fmu), tmp)
        m = FMU2Model(
            guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.modelExchange.modelIdentifier, instanceName="d"
        )
        m.instantiate()
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
        m.exitInitializationMode()
        info = fmi2EventInfo()
        info.newDiscreteStatesNeeded = fmi2True
        while info.newDiscreteStatesNeeded != fmi2False:
            m.fmi2NewDiscreteStates(m.component, ctypes.byref(info))
        m.enterContinuousTimeMode()
        nx = md.numberOfContinuousStates
        out = []
        for x, tau in points:
            buf = (ctypes.c_double * nx)(*x.tolist())
            m.setTime(0.0)
            m.setContinuousStates(buf, nx)
            m.setReal([vr[f"tau[{i + 1}]"] for i in range(n_tau)], tau.tolist())
            dx = (ctypes.c_double * nx)()
            m.getDerivatives(dx, nx)
            out.append(np.array(dx[:]))
        m.terminate()
        m.freeInstance()
        m.freeLibrary()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def _random_point(rng: np.random.Generator, fmu: Path, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    start = _start(fmu)
    q0 = np.array([start[f"q0[{i}]"] for i in range(1, n + 1)])
    q = q0 + rng.uniform(-0.5, 0.5, n)
    dq = rng.uniform(-1.0, 1.0, n)
    tau = rng.uniform(-5.0, 5.0, n)
    return q, dq, tau


def _qdq_blocks(lin, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A and B restricted to the rows and columns of q and q̇ (in that order)."""
    idx = [lin.x_names.index(f"q[{i}]") for i in range(1, n + 1)]
    idx += [lin.x_names.index(f"dq[{i}]") for i in range(1, n + 1)]
    return lin.A[np.ix_(idx, idx)], lin.B[idx, :]


def test_panda_linearisation_agrees_with_pinocchio(exe: Path, tmp_path: Path) -> None:
    fmu = _fmu("Panda")
    with zipfile.ZipFile(fmu) as zf:
        name = next(n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".dh"))
        desc = tmp_path / Path(name).name
        desc.write_bytes(zf.read(name))
    model = pinocchio_model(exe, [str(desc)])
    data = model.createData()
    n = model.nv
    start = _start(fmu)
    b = np.array([start[f"viscous[{i}]"] for i in range(1, n + 1)])
    fc = np.array([start[f"coulomb[{i}]"] for i in range(1, n + 1)])
    v_s = start["coulomb_velocity"]
    rng = np.random.default_rng(25)
    for _ in range(5):
        q, dq, tau = _random_point(rng, fmu, n)
        lin = linearize(fmu, q, dq, tau)
        A, B = _qdq_blocks(lin, n)
        friction = b * dq + fc * np.tanh(dq / v_s)
        pin.computeABADerivatives(model, data, q, dq, tau - friction)
        minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        dfdv = np.diag(b + fc / v_s / np.cosh(dq / v_s) ** 2)
        np.testing.assert_array_equal(A[:n, :n], 0.0)
        np.testing.assert_array_equal(A[:n, n:], np.eye(n))
        np.testing.assert_array_equal(B[:n], 0.0)
        assert rel(A[n:, :n], data.ddq_dq) < TOL
        assert rel(A[n:, n:], data.ddq_dv - minv @ dfdv) < TOL
        assert rel(B[n:], minv) < TOL
        assert rel(lin.xdot[n : 2 * n], pin.aba(model, data, q, dq, tau - friction)) < TOL


@pytest.mark.parametrize("robot", ["TwoLinkArm", "Panda"])
def test_linearisation_agrees_with_differences_of_the_derivatives(robot: str) -> None:
    fmu = _fmu(robot)
    n = 2 if robot == "TwoLinkArm" else 7
    rng = np.random.default_rng(7)
    q, dq, tau = _random_point(rng, fmu, n)
    lin = linearize(fmu, q, dq, tau)
    eps = 1e-6
    nx, nu = lin.A.shape[0], lin.B.shape[1]
    points = []
    for j in range(nx + nu):
        for s in (1.0, -1.0):
            x, u = lin.x0.copy(), lin.u0.copy()
            if j < nx:
                x[j] += s * eps
            else:
                u[j - nx] += s * eps
            points.append((x, u))
    dx = _derivatives(fmu, points)
    jac = np.column_stack([(dx[2 * j] - dx[2 * j + 1]) / (2 * eps) for j in range(nx + nu)])
    assert rel(lin.A, jac[:, :nx]) < 1e-6
    assert rel(lin.B, jac[:, nx:]) < 1e-6


def test_cli_writes_the_matrices_and_prints_the_eigenvalues(tmp_path: Path, capsys) -> None:
    fmu = _fmu("Panda")
    q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    out = tmp_path / "lin"
    assert main(["linearize", str(fmu), "--q", ",".join(map(str, q)), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    lin = linearize(fmu, q)
    A = np.loadtxt(out / "A.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(A, lin.A)
    np.testing.assert_array_equal(np.load(out / "B.npy"), lin.B)
    assert (out / "A.csv").read_text().splitlines()[0] == ",".join(lin.x_names)
    assert printed.count("j\n") == lin.A.shape[0]
    ev = lin.eigenvalues()
    assert f"{ev[0].real: .6g}" in printed


def test_a_wrong_number_of_angles_is_refused(tmp_path: Path, capsys) -> None:
    fmu = _fmu("Panda")
    assert main(["linearize", str(fmu), "--q", "0,0,0", "--out", str(tmp_path / "x")]) != 0
    assert "--q: expected 7 values, got 3" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
