"""A user's own robot: ``./build-fmu.sh --robot examples/robots/three_link.urdf --name ThreeLink``
(what ``./test.sh`` builds with) gives three FMUs in ``dist/ThreeLink/`` that declare the
robot's three joints, carry its URDF, and close the loop: the controller tracks the default
reference on the arm with fmpy as the master.
"""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# Each FMU and a variable it has once per joint.
FMUS = {"ThreeLinkArm": "q_true[", "SlidingModeController": "tau[", "JointTrajectory": "q_ref["}


@pytest.fixture(scope="module")
def folder(dist):
    d = dist / "ThreeLink"
    missing = [f for f in FMUS if not (d / f"{f}.fmu").is_file()]
    if missing:
        pytest.fail(
            f"missing {missing} in {d}: build with "
            "./build-fmu.sh --robot examples/robots/three_link.urdf --name ThreeLink",
            pytrace=False,
        )
    return d


def test_the_fmus_declare_three_joints_and_carry_the_urdf(folder):
    for name, per_joint in FMUS.items():
        md = read_model_description(str(folder / f"{name}.fmu"))
        assert md.coSimulation.modelIdentifier == name
        joints = {v.name for v in md.modelVariables if v.name.startswith(per_joint)}
        assert len(joints) == 3, (name, sorted(joints))
        with zipfile.ZipFile(folder / f"{name}.fmu") as z:
            files = set(z.namelist())
        assert {"resources/three_link.urdf", "resources/astsmc-model.cfg"} <= files


def _slave(path, name):
    md = read_model_description(str(path))
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    return s, {v.name: v.valueReference for v in md.modelVariables}


def test_the_closed_loop_tracks_the_default_reference(folder):
    plant, pv = _slave(folder / "ThreeLinkArm.fmu", "plant")
    ctrl, cv = _slave(folder / "SlidingModeController.fmu", "ctrl")
    ref, rv = _slave(folder / "JointTrajectory.fmu", "ref")
    for s in (plant, ctrl, ref):
        s.enterInitializationMode()
        s.exitInitializationMode()

    def vrs(table, name):
        return [table[f"{name}[{i}]"] for i in (1, 2, 3)]

    inputs = [vr for n in ("q", "dq", "q_ref", "dq_ref", "ddq_ref") for vr in vrs(cv, n)]
    h, errors = 1e-3, []
    for k in range(3000):
        r = ref.getReal(vrs(rv, "q_ref") + vrs(rv, "dq_ref") + vrs(rv, "ddq_ref"))
        y = plant.getReal(vrs(pv, "q") + vrs(pv, "dq"))
        ctrl.setReal(inputs, y + r)
        plant.setReal(vrs(pv, "tau"), ctrl.getReal(vrs(cv, "tau")))
        errors.append(np.array(y[:3]) - np.array(r[:3]))
        for s in (plant, ctrl, ref):
            s.doStep(k * h, h)
    for s in (plant, ctrl, ref):
        s.terminate()
        s.freeInstance()
    e = np.abs(np.array(errors))
    # The odd joints start a full amplitude (up to 0.5 rad) off their reference (a cosine).
    assert e[0].max() > 0.1
    assert np.all(np.isfinite(e))
    # Once on the surface (2), with Table 1's hbar1 = 1 1/s, the error decays at least as e^-t
    # (the terminal term only speeds it up); the super-twisting term reaches the surface in a
    # fraction of a second, so after 2.5 s the error is under e^-2.5 = 8 % of the start.
    assert e[-500:].max() < 0.08 * e[0].max(), e[-500:].max(axis=0)
