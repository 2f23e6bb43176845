"""The robot FMUs' end effector, joint stops and drives, through fmpy.

* ``ee_position_ref`` / ``ee_rotation_ref`` of ``dist/<Robot>/JointTrajectory.fmu`` at its
  ``q_ref``, and ``ee_position`` / ``ee_rotation`` of ``<Robot>Arm.fmu`` at its ``q_true``,
  against Pinocchio's ``framesForwardKinematics`` of the tool frame on the URDF of the
  description the FMU carries (``examples/rigid_body_eval.rs`` writes it, the tool as a fixed
  link): 1e-12 m and 1e-12 at 100 or more postures per robot.
* The plant with its defaults (stops on, drives at the effort limits) and without the stops:
  a joint moving into its stop meets it, ``at_limit`` and ``limit_contacts`` say so.
* A saved FMU state restores the drives' and the stops' state.
* Bad stop and drive parameters fail ``fmi2ExitInitializationMode`` with the reason.
* A Cartesian circle of the trajectory FMU: ``ee_position_ref`` against Pinocchio at
  ``q_ref``, on the circle, orientation held; paths out of reach, through a singularity or
  with bad numbers refused at initialization with the reason.
* The plant's first joint-stop contact of a run is logged once as a warning, through FMI 2.0
  and FMI 3.0.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)

from astsmc_harness.core.paths import dist_dir, fmu_paths

REPO = Path(__file__).resolve().parents[2]
ROBOTS = ["Panda", "Puma560", "UR5"]
TOL = 1e-12
_Logger6 = ctypes.CFUNCTYPE(
    None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p
)


@pytest.fixture(scope="module")
def exe() -> Path:
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "rigid_body_eval"], cwd=REPO, check=True)
    return REPO / "target" / "release" / "examples" / "rigid_body_eval"


def run(exe: Path, args: list[str]) -> str:
    p = subprocess.run([str(exe), *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def fmu_of(robot: str, role: str) -> Path:
    path = fmu_paths(dist_dir(), robot)[role]
    if not path.is_file():
        pytest.fail(f"missing {path} — build it with ./build-fmu.sh", pytrace=False)
    return path


class Kinematics:
    """Pinocchio's model of the description inside an FMU, and its tool frame."""

    def __init__(self, exe: Path, fmu: Path, tmp: Path):
        with zipfile.ZipFile(fmu) as zf:
            name = next(n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".dh"))
            desc = tmp / Path(name).name
            desc.write_bytes(zf.read(name))
        self.model = pin.buildModelFromXML(run(exe, ["urdf", str(desc)]))
        self.data = self.model.createData()
        tool = run(exe, ["tool", str(desc)]).strip()
        self.frame = self.model.getFrameId(tool if self.model.existFrame(tool) else f"{tool}_tool")

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(self.model, self.data, q)
        m = self.data.oMf[self.frame]
        return m.translation.copy(), m.rotation.copy()


@contextmanager
def slave(fmu: Path, ints: dict[str, int], reals: dict[str, float], bools: dict[str, bool] | None = None) -> Iterator:
    """An initialized FMU 2 instance and its value references."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    tmp = tempfile.mkdtemp(prefix="astsmc_ee_")
    try:
        extract(str(fmu), tmp)
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        try:
            s.setupExperiment(startTime=0.0)
            if ints:
                s.setInteger([vr[k] for k in ints], list(ints.values()))
            if reals:
                s.setReal([vr[k] for k in reals], list(reals.values()))
            if bools:
                s.setBoolean([vr[k] for k in bools], list(bools.values()))
            s.enterInitializationMode()
            s.exitInitializationMode()
            yield s, vr
            s.terminate()
        finally:
            s.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def names(base: str, n: int) -> list[str]:
    return [f"{base}[{i}]" for i in range(1, n + 1)]


def pose_error(kin: Kinematics, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> tuple[float, float]:
    p, r = kin.pose(q)
    return float(np.max(np.abs(pos - p))), float(np.max(np.abs(rot.reshape(3, 3) - r)))


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_trajectorys_reference_end_effector_agrees_with_pinocchio(exe: Path, tmp_path: Path, robot: str) -> None:
    fmu = fmu_of(robot, "Trajectory")
    kin = Kinematics(exe, fmu, tmp_path)
    n = kin.model.nv
    worst = [0.0, 0.0]
    moved = []
    with slave(fmu, {}, {}) as (s, vr):
        q_vr = [vr[k] for k in names("q_ref", n)]
        p_vr = [vr[k] for k in names("ee_position_ref", 3)]
        r_vr = [vr[k] for k in names("ee_rotation_ref", 9)]
        h = 0.1
        for k in range(120):  # 12 s: more than the default sinusoids' 10 s period
            q = np.array(s.getReal(q_vr))
            pos, rot = np.array(s.getReal(p_vr)), np.array(s.getReal(r_vr))
            e = pose_error(kin, q, pos, rot)
            worst = [max(worst[0], e[0]), max(worst[1], e[1])]
            moved.append(pos)
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    print(f"{robot} trajectory: position {worst[0]:.2e} m, rotation {worst[1]:.2e}")
    assert np.ptp(np.array(moved), axis=0).max() > 0.05  # the tool moves: not vacuous
    assert worst[0] < TOL and worst[1] < TOL


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_plants_end_effector_agrees_with_pinocchio_and_the_stops_are_reported(
    exe: Path, tmp_path: Path, robot: str
) -> None:
    fmu = fmu_of(robot, "Plant")
    kin = Kinematics(exe, fmu, tmp_path)
    n = kin.model.nv
    ints = {"disturbance": 1}  # none
    # Joint 2 starts 10 mrad below its upper limit, moving towards it at 1 rad/s.
    upper = float(kin.model.upperPositionLimit[1])
    start = {"q0[2]": upper - 0.01, "dq0[2]": 1.0}
    results = {}
    for stops in (True, False):
        worst = [0.0, 0.0]
        with slave(fmu, ints, start, {"joint_stops": stops}) as (s, vr):
            q_vr = [vr[k] for k in names("q_true", n)]
            p_vr = [vr[k] for k in names("ee_position", 3)]
            r_vr = [vr[k] for k in names("ee_rotation", 9)]
            lim_vr = [vr[k] for k in names("at_limit", n)]
            h = 0.01
            seen = np.zeros(n, dtype=int)
            for k in range(100):  # 1 s without torque
                s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
                q = np.array(s.getReal(q_vr))
                e = pose_error(kin, q, np.array(s.getReal(p_vr)), np.array(s.getReal(r_vr)))
                worst = [max(worst[0], e[0]), max(worst[1], e[1])]
                seen |= np.abs(np.array(s.getInteger(lim_vr)))
            contacts = s.getInteger([vr["limit_contacts"]])[0]
        print(f"{robot} plant, stops {stops}: position {worst[0]:.2e} m, rotation {worst[1]:.2e}, contacts {contacts}")
        assert worst[0] < TOL and worst[1] < TOL
        results[stops] = (contacts, seen, q)
    # Without stops nothing is counted (the joint passes its limit); with them it meets one.
    assert results[False][0] == 0 and results[False][1][1] == 1
    assert results[True][0] >= 1 and results[True][1][1] == 1


def test_a_saved_state_restores_the_drives_and_the_stops() -> None:
    fmu = fmu_of("Panda", "Plant")
    n = 7
    reals = {f"actuator_time_constant[{i}]": 0.01 for i in range(1, n + 1)}
    with slave(fmu, {"disturbance": 1}, reals) as (s, vr):
        outs = [vr[k] for k in names("q_true", n) + names("tau_drive", n)]
        tau_vr = [vr[k] for k in names("tau", n)]
        s.setReal(tau_vr, [60.0, 60.0, 0.0, 60.0, 0.0, 0.0, 0.0])
        h = 0.01
        for k in range(50):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        state = s.getFMUstate()
        before = (s.getReal(outs), s.getInteger([vr["limit_contacts"]]))
        run_a = []
        for k in range(50, 80):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            run_a.append((s.getReal(outs), s.getInteger([vr["limit_contacts"]])))
        s.setFMUstate(state)
        assert (s.getReal(outs), s.getInteger([vr["limit_contacts"]])) == before
        run_b = []
        for k in range(50, 80):
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            run_b.append((s.getReal(outs), s.getInteger([vr["limit_contacts"]])))
        s.freeFMUstate(state)
    assert run_a == run_b
    assert run_a[-1][1][0] >= 1  # the run met a stop: the contacts are part of what is restored


def logged_init(fmu: Path, reals: dict[str, float]) -> tuple[bool, list[str]]:
    """Whether ``fmi2ExitInitializationMode`` succeeded after setting ``reals``, and the log."""
    ok, messages, _ = logged_run(fmu, {}, reals, 0)
    return ok, messages


def logged_run(
    fmu: Path, ints: dict[str, int], reals: dict[str, float], steps: int, h: float = 0.01
) -> tuple[bool, list[str], list[int]]:
    """Whether ``fmi2ExitInitializationMode`` succeeded after setting ``ints`` and ``reals``,
    then ``steps`` steps of ``h``; the messages logged and their statuses."""
    messages: list[str] = []
    statuses: list[int] = []
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}

    # The FMU calls logger(env, name, status, category, "%s", message); on x86_64 Linux a
    # six-argument callback reads the message (as tests/python/test_fmi_layer.py does).
    def log(_env, _name, status, _category, _fmt, arg) -> None:
        messages.append((arg or b"").decode(errors="replace"))
        statuses.append(status)

    keep = _Logger6(log)
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = ctypes.cast(keep, fmi2CallbackLoggerTYPE)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    tmp = tempfile.mkdtemp(prefix="astsmc_ee_")
    ok = True
    try:
        extract(str(fmu), tmp)
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate(callbacks=callbacks, loggingOn=True)
        try:
            s.setupExperiment(startTime=0.0)
            if ints:
                s.setInteger([vr[k] for k in ints], list(ints.values()))
            if reals:
                s.setReal([vr[k] for k in reals], list(reals.values()))
            s.enterInitializationMode()
            try:
                s.exitInitializationMode()
            except FMICallException:
                ok = False
            for k in range(steps if ok else 0):
                s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        finally:
            s.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return ok, messages, statuses


def test_a_start_beyond_a_limit_is_a_warning() -> None:
    ok, messages = logged_init(fmu_of("Panda", "Plant"), {"q0[4]": 0.1})  # joint 4: [-3.07, -0.07] rad
    assert ok
    assert any("q0[4] = 0.1 rad is beyond the joint's limit" in m for m in messages), messages
    ok, messages = logged_init(fmu_of("Panda", "Plant"), {"q0[4]": -1.0})
    assert ok and not any("beyond the joint's limit" in m for m in messages), messages


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("limit_stiffness[2]", -1.0, "limit_stiffness[2]"),
        ("limit_damping[3]", -0.1, "limit_damping[3]"),
        ("actuator_time_constant[1]", -1e-3, "actuator_time_constant[1]"),
        ("encoder_resolution[4]", -1e-4, "encoder_resolution[4]"),
        ("drive_torque_limit[5]", -2.0, "drive_torque_limit[5]"),
    ],
)
def test_bad_stop_and_drive_parameters_fail_initialization(name: str, value: float, reason: str) -> None:
    ok, messages = logged_init(fmu_of("Puma560", "Plant"), {name: value})
    assert not ok
    assert any(reason in m for m in messages), messages


# ----- Cartesian paths of the trajectory FMU ----------------------------------------------

# Start postures away from singularities, inside the limits (as in tests/it/cartesian_fmu.rs).
POSTURES = {
    "Panda": [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4],
    "Puma560": [0.0, -np.pi / 4, np.pi, 0.0, np.pi / 4, 0.0],
    "UR5": [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0],
}
LINE, CIRCLE = 2, 3  # cartesian_path: none, line, circle


def start(robot: str) -> dict[str, float]:
    return {f"q_start[{i}]": q for i, q in enumerate(POSTURES[robot], start=1)}


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_cartesian_circles_reference_end_effector_agrees_with_pinocchio_and_stays_on_the_circle(
    exe: Path, tmp_path: Path, robot: str
) -> None:
    fmu = fmu_of(robot, "Trajectory")
    kin = Kinematics(exe, fmu, tmp_path)
    n = kin.model.nv
    radius = 0.05
    reals = {**start(robot), "circle_radius": radius, "circle_center_direction[2]": -1.0, "path_speed": 0.1}
    worst = [0.0, 0.0]
    path = [0.0, 0.0, 0.0]
    positions = []
    with slave(fmu, {"cartesian_path": CIRCLE}, reals) as (s, vr):
        q_vr = [vr[k] for k in names("q_ref", n)]
        p_vr = [vr[k] for k in names("ee_position_ref", 3)]
        r_vr = [vr[k] for k in names("ee_rotation_ref", 9)]
        h = 0.01
        for k in range(360):  # 2 pi 5 cm at 0.1 m/s with 0.2 s ramps: 3.34 s
            q = np.array(s.getReal(q_vr))
            pos, rot = np.array(s.getReal(p_vr)), np.array(s.getReal(r_vr))
            e = pose_error(kin, q, pos, rot)
            worst = [max(worst[0], e[0]), max(worst[1], e[1])]
            if k == 0:
                p0, r0 = pos, rot
                centre = p0 + np.array([0.0, -radius, 0.0])
            path = [
                max(path[0], abs(np.linalg.norm(pos - centre) - radius)),
                max(path[1], abs(pos[2] - p0[2])),
                max(path[2], float(np.max(np.abs(rot - r0)))),
            ]
            positions.append(pos)
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    print(
        f"{robot} Cartesian circle: Pinocchio position {worst[0]:.2e} m, rotation {worst[1]:.2e}; "
        f"off the circle {path[0]:.2e} m, off its plane {path[1]:.2e} m, orientation {path[2]:.2e}"
    )
    assert np.ptp(np.array(positions), axis=0).max() > 0.09  # the tool went round: not vacuous
    assert worst[0] < TOL and worst[1] < TOL
    assert max(path) < 1e-9
    assert np.linalg.norm(positions[-1] - p0) < 1e-9  # a full turn ends where it began


@pytest.mark.parametrize(
    ("ints", "reals", "reason"),
    [
        # Beyond the UR5's reach, with the singularity check off (else the stretched elbow's
        # singularity is met first).
        ({"cartesian_path": LINE}, {"line_offset[1]": -3.0, "min_manipulability": 0.0}, "leaves the workspace"),
        ({"cartesian_path": LINE}, {"line_offset[1]": 3.0}, "the path meets a singularity"),
        ({"cartesian_path": LINE}, {"path_speed": 0.0}, "path_speed = 0 m/s is invalid"),
        ({"cartesian_path": CIRCLE}, {"circle_radius": -0.05}, "circle_radius = -0.05 m is invalid"),
    ],
)
def test_a_cartesian_path_out_of_reach_or_with_bad_numbers_fails_initialization(
    ints: dict[str, int], reals: dict[str, float], reason: str
) -> None:
    ok, messages, _ = logged_run(fmu_of("UR5", "Trajectory"), ints, {**start("UR5"), **reals}, 0)
    assert not ok
    assert any(reason in m for m in messages), messages
    if "workspace" in reason or "singularity" in reason:
        assert any("refused at t = " in m and "tool position (" in m for m in messages), messages


def test_the_first_stop_contact_of_a_run_is_logged_once_as_a_warning(exe: Path, tmp_path: Path) -> None:
    fmu = fmu_of("Panda", "Plant")
    upper = float(Kinematics(exe, fmu, tmp_path).model.upperPositionLimit[0])
    # Joint 1 at 3 rad/s towards its upper stop, 10 mrad away, without damping or friction:
    # it bounces off that stop and meets the lower one 2 s later.
    reals = {"q0[1]": upper - 0.01, "dq0[1]": 3.0, "limit_damping[1]": 0.0, "viscous[1]": 0.0, "coulomb[1]": 0.0}
    ok, messages, statuses = logged_run(fmu, {"disturbance": 1}, reals, 300)
    assert ok
    warnings = [m for m, st in zip(messages, statuses, strict=True) if st == 1]  # fmi2Warning
    print(warnings)
    assert len(warnings) == 1, messages
    assert "first joint-stop contact of the run: joint 1 reached its upper limit" in warnings[0]


def test_the_fmi3_plant_logs_the_first_stop_contact_of_a_run_once_as_a_warning() -> None:
    from astsmc_harness.core.fmu3 import Fmu3Component

    fmu = fmu_of("Panda", "Plant").parent / "fmi3" / "PandaArm.fmu"
    upper = 2.8973  # joint 1 of the Panda (robots/panda/panda.dh)
    plant = Fmu3Component("plant", fmu)
    try:
        plant.setup(0.0, None)
        plant.set_values(
            {
                "q0[1]": upper - 0.01,
                "dq0[1]": 3.0,
                "limit_damping[1]": 0.0,
                "viscous[1]": 0.0,
                "coulomb[1]": 0.0,
                "disturbance": 1,
            }
        )
        plant.enter_initialization()
        plant.exit_initialization()
        step = plant.stepper()
        h = 0.01
        for k in range(300):
            step(k * h, h)
        contacts = plant.get_values(["limit_contacts"])["limit_contacts"]
        log = list(plant.log)
    finally:
        plant.close()
    warnings = [m for m in log if "first joint-stop contact" in m]
    print(contacts, warnings)
    assert contacts >= 2
    assert len(warnings) == 1, log
    assert warnings[0].startswith("[Warning] first joint-stop contact of the run: joint 1 reached its upper limit")
