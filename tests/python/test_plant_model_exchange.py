"""The plant FMUs' Model Exchange face, integrated by fmpy's CVODE, against their Co-Simulation
face and against Pinocchio's forward dynamics integrated by SciPy's DOP853.

The three integrate ``M(q) q̈ = τ − C(q, q̇) q̇ − G(q) − F(q̇)`` from rest at the FMU's ``q0``
under one recorded torque history, held over each 1 ms step (the PD with gravity compensation
of :mod:`test_robot_plant_vs_pinocchio`, recorded while integrating the Pinocchio model):

* ``fmpy.simulate_fmu(fmi_type="ModelExchange", solver="CVode", relative_tolerance=RTOL)``
  with the torques as an input signal that jumps at every step (each time listed twice, so
  fmpy stops the solver there and restarts it);
* the Co-Simulation face with ``integrator = dopri54``, ``rel_tol = abs_tol = 1e-12``;
* Pinocchio 4.1.0 on the description (the robot's in the FMU, ``robots/two_link`` for the
  2-link arm, which is the paper's arm: J1, J2 as armature), DOP853 at 1e-12.

The disturbance is off and there is no noise. Stated tolerance: the joint angles of the ME
run agree with both to 1e-7 rad at every communication point over 2 s (Panda, PUMA 560, UR5,
2-link), with CVODE at RTOL = 1e-14 (fmpy sets the absolute tolerance to RTOL times the
states' nominal values, 1). The replay is open loop, and the Panda's posture is unstable
(``astsmc linearize`` gives eigenvalues up to +3.4 /s): a state error grows like e^{3.4 t}
along it. Measured on the Panda, ME against CS: after 0.5 s 1.6e-9 rad at rtol 1e-10 and
1.6e-11 rad at 1e-12; over 2 s 5.7e-4, 5.7e-6 and 6.4e-8 rad at 1e-10, 1e-12, 1e-14; the
Co-Simulation face agrees with Pinocchio to 1.1e-11 rad. The UR5 likewise: 6.1e-4, 5.8e-6 and
7.6e-8 rad at 1e-10, 1e-12, 1e-14 (the CS face 4.7e-11 rad from Pinocchio). So at the issue's rtol 1e-10 what
separates the runs is the importer's integrator amplified by the arm, not the model: the 2-link
case checks that the difference shrinks with the tolerance.

The FMI 3.0 archives of the same four plants (``dist/fmi3/TwoLinkArm.fmu``,
``dist/<Robot>/fmi3/<Robot>Arm.fmu``: the same binary's FMI 3 face) are checked the same way, with
the same tolerances: their Model Exchange face under fmpy's CVODE (the torques an FMI 3 array
input) against their own Co-Simulation face, driven through ``fmi3DoStep``, and Pinocchio.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from helpers import REPO, info, pinocchio_model
from test_robot_plant_vs_pinocchio import STOP, H, Reference, fmu_run
from test_robot_plant_vs_pinocchio import exe as exe  # noqa: F401  (the fixture)

from astsmc_harness.core.linearize import plant_fmu

TOL_Q = 1e-7  # rad
RTOL = 1e-14
ROBOTS = ["Panda", "Puma560", "UR5", "TwoLinkArm"]
# The UR5's last wrist has 1.3e-4 kg·m² about its axis: the recorded PD's gains scale with the
# true inertia there, not the 0.05 kg·m² floor the other arms' histories use, under which the PD
# held over 1 ms is unstable on that joint (kd·H/I = 7.6) and spins it up.
MIN_INERTIA = {"UR5": 0.0}


class DescriptionReference(Reference):
    """Pinocchio's model of the description file ``desc``, with the FMU's ``q0``."""

    def __init__(self, exe: Path, fmu: Path, desc: Path):
        self.model = pinocchio_model(exe, [str(desc)])
        self.data = self.model.createData()
        self.n = self.model.nv
        meta = info(exe, [str(desc)])
        self.viscous, self.coulomb = meta["viscous"], meta["coulomb"]
        start = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
        self.v_s = float(start.get("coulomb_velocity", 1.0))
        self.q0 = np.array([float(start[f"q0[{i}]"]) for i in range(1, self.n + 1)])


def _none(fmu: Path) -> int:
    md = read_model_description(str(fmu))
    v = next(v for v in md.modelVariables if v.name == "disturbance")
    return int(next(it.value for it in v.declaredType.items if it.name == "none"))


def me_run(fmu: Path, taus: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    """q at every communication point of the Model Exchange face under ``taus``."""
    steps, n = taus.shape
    times = np.arange(steps + 1) * H
    signal = np.zeros(2 * steps, dtype=[("time", float)] + [(f"tau[{i}]", float) for i in range(1, n + 1)])
    signal["time"] = np.repeat(times, 2)[1:-1]
    for i in range(n):
        signal[f"tau[{i + 1}]"] = np.repeat(taus[:, i], 2)
    names = [f"q[{i}]" for i in range(1, n + 1)]
    res = simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=rtol,
        stop_time=STOP,
        output_interval=H,
        input=signal,
        output=names,
        start_values={"disturbance": _none(fmu)},
    )
    # The state is continuous: at an event time either row (before or after) will do.
    idx = np.searchsorted(res["time"], times - 1e-12)
    assert np.allclose(res["time"][idx], times, rtol=0, atol=1e-12)
    return np.column_stack([res[c][idx] for c in names])


@pytest.fixture(scope="module", params=ROBOTS)
def case(request, exe, tmp_path_factory):  # noqa: F811
    robot = request.param
    fmu = plant_fmu(robot, REPO / "dist")
    if robot == "TwoLinkArm":
        ref = DescriptionReference(exe, fmu, REPO / "robots" / "two_link" / "two_link.dh")
    else:
        ref = Reference(exe, fmu, tmp_path_factory.mktemp(robot))
    taus, states = ref.pd_run(**({"min_inertia": MIN_INERTIA[robot]} if robot in MIN_INERTIA else {}))
    return robot, fmu, ref, taus, states


def test_model_exchange_agrees_with_co_simulation_and_pinocchio(case):
    robot, fmu, ref, taus, states = case
    n = ref.n
    me = me_run(fmu, taus)
    cs = fmu_run(fmu, taus)[:, :n]
    pin_q = states[:, :n]
    vs_pin = float(np.max(np.abs(me - pin_q)))
    vs_cs = float(np.max(np.abs(me - cs)))
    print(f"{robot}: ME vs Pinocchio {vs_pin:.2e} rad, ME vs CS {vs_cs:.2e} rad over {STOP:g} s")
    # the arm moves: every joint travels
    assert np.all(np.ptp(pin_q, axis=0) > 0.2)
    assert vs_pin <= TOL_Q, f"{robot}: ME differs from Pinocchio by {vs_pin:.3e} rad"
    assert vs_cs <= TOL_Q, f"{robot}: ME differs from Co-Simulation by {vs_cs:.3e} rad"
    if robot == "TwoLinkArm":
        # what is left at rtol 1e-10 is the importer's integrator: it shrinks with the tolerance
        loose = float(np.max(np.abs(me_run(fmu, taus, 1e-10) - pin_q)))
        print(f"{robot}: ME vs Pinocchio {loose:.2e} rad at rtol 1e-10")
        assert vs_pin < loose / 10


def fmi3_archive(fmu: Path) -> Path:
    """The FMI 3.0 archive beside an FMI 2.0 one (``dist/X.fmu`` -> ``dist/fmi3/X.fmu``)."""
    path = fmu.parent / "fmi3" / fmu.name
    assert path.is_file(), f"{path}: build it with ./build-fmu.sh"
    return path


def me_run3(fmu: Path, taus: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    """q at every communication point of the FMI 3 Model Exchange face under ``taus`` (the
    input ``tau`` an array: one column of ``n`` values)."""
    steps, n = taus.shape
    times = np.arange(steps + 1) * H
    signal = np.zeros(2 * steps, dtype=[("time", float), ("tau", float, (n,))])
    signal["time"] = np.repeat(times, 2)[1:-1]
    signal["tau"] = np.repeat(taus, 2, axis=0)
    res = simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=rtol,
        stop_time=STOP,
        output_interval=H,
        input=signal,
        output=["q"],
        start_values={"disturbance": _none(fmu)},
    )
    idx = np.searchsorted(res["time"], times - 1e-12)
    assert np.allclose(res["time"][idx], times, rtol=0, atol=1e-12)
    return np.asarray(res["q"][idx]).reshape(len(times), n)


def cs_run3(fmu: Path, taus: np.ndarray) -> np.ndarray:
    """q_true at every communication point of the FMI 3 Co-Simulation face under ``taus``,
    as :func:`test_robot_plant_vs_pinocchio.fmu_run` drives the FMI 2 one (dopri54 at 1e-12)."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    items = {
        v.name: {it.name: int(it.value) for it in v.declaredType.items}
        for v in md.modelVariables
        if v.type == "Enumeration"
    }
    n = taus.shape[1]
    tmp = tempfile.mkdtemp(prefix="astsmc_cs3_")
    try:
        extract(str(fmu), tmp)
        slave = FMU3Slave(
            guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arm"
        )
        slave.instantiate()
        try:
            slave.enterInitializationMode(startTime=0.0)
            slave.setInt64(
                [vr["disturbance"], vr["integrator"]], [items["disturbance"]["none"], items["integrator"]["dopri54"]]
            )
            reals = {"noise_q": 0.0, "noise_dq": 0.0, "rel_tol": 1e-12, "abs_tol": 1e-12}
            slave.setFloat64([vr[k] for k in reals], list(reals.values()))
            slave.exitInitializationMode()
            rows = [slave.getFloat64([vr["q_true"]], n)]
            for k, tau in enumerate(taus):
                slave.setFloat64([vr["tau"]], list(tau))
                slave.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
                rows.append(slave.getFloat64([vr["q_true"]], n))
            slave.terminate()
        finally:
            slave.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return np.array(rows)


def test_fmi3_model_exchange_agrees_with_fmi3_co_simulation_and_pinocchio(case):
    robot, fmu, ref, taus, states = case
    fmu3 = fmi3_archive(fmu)
    n = ref.n
    me = me_run3(fmu3, taus)
    cs = cs_run3(fmu3, taus)
    pin_q = states[:, :n]
    vs_pin = float(np.max(np.abs(me - pin_q)))
    vs_cs = float(np.max(np.abs(me - cs)))
    cs_vs_pin = float(np.max(np.abs(cs - pin_q)))
    print(
        f"{robot} (FMI 3): ME vs Pinocchio {vs_pin:.2e} rad, ME vs CS {vs_cs:.2e} rad, "
        f"CS vs Pinocchio {cs_vs_pin:.2e} rad over {STOP:g} s"
    )
    assert np.all(np.ptp(pin_q, axis=0) > 0.2)
    assert vs_pin <= TOL_Q, f"{robot}: FMI 3 ME differs from Pinocchio by {vs_pin:.3e} rad"
    assert vs_cs <= TOL_Q, f"{robot}: FMI 3 ME differs from FMI 3 Co-Simulation by {vs_cs:.3e} rad"
    # the FMI 3 Co-Simulation face is the FMI 2 one's arithmetic
    assert cs_vs_pin <= TOL_Q
    if robot == "TwoLinkArm":
        loose = float(np.max(np.abs(me_run3(fmu3, taus, 1e-10) - pin_q)))
        print(f"{robot} (FMI 3): ME vs Pinocchio {loose:.2e} rad at rtol 1e-10")
        assert vs_pin < loose / 10
