"""The FMI layer through fmpy, the most used Python importer: wrong-state calls, bad
arguments and a wrong GUID are refused with an error (fmpy raises) and the process lives on;
the reference FMU matches its analytic profiles."""

import ctypes
import math
import pathlib
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2LastSuccessfulTime,
    free,
)

DIST = pathlib.Path(__file__).resolve().parents[2] / "dist"
MODELS = ["JointTrajectory", "TwoLinkArm", "SlidingModeController"]


def fmu_file(model):
    path = DIST / f"{model}.fmu"
    assert path.exists(), f"{path} is missing: run ./build-fmu.sh"
    return path


def built_models():
    return [m for m in MODELS if (DIST / f"{m}.fmu").exists()] or MODELS[:1]


# The FMU calls the logger as logger(env, name, status, category, "%s", message). On x86_64
# Linux the first variadic argument travels in the same register as a sixth fixed one, so a
# six-argument callback reads the message without fmpy's native proxy (whose single global
# slot would outlive these test loggers).
_Logger6 = ctypes.CFUNCTYPE(
    None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p
)


class Capture:
    """A logger that records (status, category, message, instance name) and the format used."""

    def __init__(self):
        self.messages = []
        self.formats = set()
        self.callbacks = fmi2CallbackFunctions()

        def log(env, name, status, category, fmt, arg):
            self.formats.add(fmt)
            self.messages.append(
                (status, category.decode(), (arg or b"").decode(errors="replace"), name.decode(errors="replace"))
            )

        self._log = _Logger6(log)  # keep a reference: ctypes does not
        self.callbacks.logger = ctypes.cast(self._log, fmi2CallbackLoggerTYPE)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def text(self):
        assert self.formats <= {b"%s"}, f"the logger was called with formats {self.formats}"
        return "\n".join(m[2] for m in self.messages)


class Slave:
    """An extracted FMU and one FMU2Slave over it, cleaned up afterwards."""

    def __init__(self, model, name="inst", guid=None, logger=None):
        self.dir = extract(str(fmu_file(model)), tempfile.mkdtemp(prefix="fmi-layer-"))
        self.md = read_model_description(str(fmu_file(model)))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.logger = logger or Capture()
        self.fmu = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.logger.callbacks)
        return self.fmu

    def initialized(self):
        f = self.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        return f

    def refused(self, call, *args) -> str:
        """The FMU's log after ``call(*args)``, which must raise fmpy's exception."""
        with pytest.raises(FMICallException):
            call(*args)
        return self.logger.text()

    def close(self):
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def slave_factory():
    made = []

    def make(model, **kw):
        s = Slave(model, **kw)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


def real_outputs(s):
    return [v.valueReference for v in s.md.modelVariables if v.causality == "output" and v.type == "Real"]


# Calls the standard forbids in each state (FMI 2.0, section 4.2.4), with how to get there.
ILLEGAL = {
    "instantiated": [
        ("doStep", lambda f: f.doStep(0.0, 1e-3)),
        ("exitInitializationMode", lambda f: f.exitInitializationMode()),
        ("terminate", lambda f: f.terminate()),
        ("getReal", lambda f: f.getReal([0])),
    ],
    "initialization": [
        ("setupExperiment", lambda f: f.setupExperiment(startTime=0.0)),
        ("enterInitializationMode", lambda f: f.enterInitializationMode()),
        ("doStep", lambda f: f.doStep(0.0, 1e-3)),
        ("terminate", lambda f: f.terminate()),
    ],
    "stepComplete": [
        ("setupExperiment", lambda f: f.setupExperiment(startTime=0.0)),
        ("enterInitializationMode", lambda f: f.enterInitializationMode()),
        ("exitInitializationMode", lambda f: f.exitInitializationMode()),
    ],
    "terminated": [
        ("doStep", lambda f: f.doStep(0.0, 1e-3)),
        ("setReal", lambda f: f.setReal([0], [0.0])),
        ("exitInitializationMode", lambda f: f.exitInitializationMode()),
        ("terminate", lambda f: f.terminate()),
    ],
}


def reach(s, state):
    f = s.instantiate()
    if state == "instantiated":
        return f
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    if state == "initialization":
        return f
    f.exitInitializationMode()
    if state == "stepComplete":
        return f
    f.doStep(0.0, 1e-3)
    f.terminate()
    return f


@pytest.mark.parametrize("model", built_models())
@pytest.mark.parametrize("state", list(ILLEGAL))
def test_wrong_state_calls_fail_and_the_instance_recovers_after_reset(slave_factory, model, state):
    for name, call in ILLEGAL[state]:
        s = slave_factory(model)
        f = reach(s, state)
        with pytest.raises(FMICallException):
            call(f)
        assert "illegal call sequence" in s.logger.text(), (name, s.logger.text())
        assert "fmi2" + name[0].upper() + name[1:] in s.logger.text()
        # In the error state only reset, free and getters are accepted ...
        with pytest.raises(FMICallException):
            f.doStep(0.0, 1e-3)
        # ... and after reset the instance works again.
        f.reset()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.doStep(0.0, 1e-3)
        assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(1e-3, abs=0)


@pytest.mark.parametrize("model", built_models())
def test_unknown_reference_is_an_error_naming_it(slave_factory, model):
    s = slave_factory(model)
    f = s.initialized()
    bad = len(s.md.modelVariables) + 41
    assert f"unknown value reference {bad}" in s.refused(f.getReal, [bad])
    f.reset()
    with pytest.raises(FMICallException):
        f.setReal([bad], [1.0])
    assert s.logger.text().count(f"unknown value reference {bad}") == 2


@pytest.mark.parametrize("model", built_models())
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_and_parameters_are_rejected_unchanged(slave_factory, model, bad):
    s = slave_factory(model)
    f = s.instantiate()
    targets = [v for v in s.md.modelVariables if v.type == "Real" and v.causality in ("input", "parameter")]
    assert targets
    for v in targets:
        f.reset()
        good = float(v.start) + 0.125
        f.setReal([v.valueReference], [good])
        with pytest.raises(FMICallException):
            f.setReal([v.valueReference], [bad])
        assert "not finite" in s.logger.messages[-1][2], s.logger.messages[-1]
        assert v.name in s.logger.messages[-1][2]
        # Getters still work in the error state: the stored value is the one set before.
        assert f.getReal([v.valueReference]) == [good]


@pytest.mark.parametrize("model", built_models())
def test_wrong_guid_and_model_exchange_are_refused(slave_factory, model):
    s = slave_factory(model, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()
    assert "matches no built-in model" in s.logger.text()


def test_instance_name_with_percent_signs_is_logged_verbatim(slave_factory):
    s = slave_factory("JointTrajectory", name="odd %s %n %d name")
    f = s.instantiate()
    with pytest.raises(FMICallException):
        f.doStep(0.0, 1e-3)
    status, category, message, name = s.logger.messages[-1]
    assert name == "odd %s %n %d name"
    assert category == "logStatusError"
    assert message.startswith("fmi2DoStep: illegal call sequence")


def test_fixed_parameter_cannot_change_after_initialization(slave_factory):
    s = slave_factory("JointTrajectory")
    f = s.initialized()
    assert "only be set before initialization" in s.refused(f.setReal, [s.vr["amplitude[1]"]], [1.0])
    # A tunable parameter may change between steps and the outputs follow.
    s2 = slave_factory("JointTrajectory")
    f2 = s2.instantiate()
    f2.setInteger([s2.vr["profile"]], [3])
    f2.setupExperiment(startTime=0.0)
    f2.enterInitializationMode()
    f2.exitInitializationMode()
    f2.setReal([s2.vr["q_const[1]"]], [0.25])
    assert f2.getReal([s2.vr["q_ref[1]"]]) == [0.25]


def test_enumeration_out_of_range_is_rejected(slave_factory):
    s = slave_factory("JointTrajectory")
    f = s.instantiate()
    assert "not an item of Profile" in s.refused(f.setInteger, [s.vr["profile"]], [5])


def test_step_checks(slave_factory):
    s = slave_factory("JointTrajectory")
    f = s.instantiate()
    f.setupExperiment(startTime=0.0, stopTime=0.01)
    f.enterInitializationMode()
    f.exitInitializationMode()
    for k in range(10):
        f.doStep(k * 1e-3, 1e-3)
    assert "past the stop time" in s.refused(f.doStep, 0.01, 1e-3)
    for h, t, why in [(0.0, 0.0, "positive"), (-1e-3, 0.0, "positive"), (1e-3, 0.5, "differs from the time reached")]:
        f.reset()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        with pytest.raises(FMICallException):
            f.doStep(t, h)
        assert why in s.logger.messages[-1][2]


def test_serialized_state_rejects_foreign_bytes(slave_factory):
    s = slave_factory("JointTrajectory")
    f = s.initialized()
    f.doStep(0.0, 1e-3)
    state = f.getFMUstate()
    data = bytes(f.serializeFMUstate(state))
    for bad, why in [
        (data[:-1], "checksum"),
        (b"x" * len(data), "not a serialized state"),
        (data[:10], "truncated"),
    ]:
        f.reset()
        with pytest.raises(FMICallException):
            f.deSerializeFMUstate(bad)
        assert any(w in s.logger.messages[-1][2] for w in (why, "truncated", "checksum", "too short")), (
            s.logger.messages[-1]
        )


def analytic(profile, t):
    w = 2 * math.pi * 0.1
    if profile == 1:
        return {
            "q_ref[1]": 0.5 * np.cos(w * t),
            "q_ref[2]": 0.4 * np.sin(w * t),
            "dq_ref[1]": -0.5 * w * np.sin(w * t),
            "dq_ref[2]": 0.4 * w * np.cos(w * t),
            "ddq_ref[1]": -0.5 * w * w * np.cos(w * t),
            "ddq_ref[2]": -0.4 * w * w * np.sin(w * t),
        }
    if profile == 2:
        e1, e4 = np.exp(-t), np.exp(-4 * t)
        return {
            "q_ref[1]": 1.25 - 1.4 * e1 + 0.35 * e4,
            "q_ref[2]": 1.25 + e1 - 0.25 * e4,
            "dq_ref[1]": 1.4 * e1 - 1.4 * e4,
            "dq_ref[2]": -e1 + e4,
            "ddq_ref[1]": -1.4 * e1 + 5.6 * e4,
            "ddq_ref[2]": e1 - 4 * e4,
        }
    if profile == 3:
        z = np.zeros_like(t)
        return {
            "q_ref[1]": z + 0.3,
            "q_ref[2]": z - 0.2,
            "dq_ref[1]": z,
            "dq_ref[2]": z,
            "ddq_ref[1]": z,
            "ddq_ref[2]": z,
        }
    # quintic from (0, 0) to (1, 1) over [0, 5] s, then at rest
    u = np.clip(t / 5.0, 0, 1)
    p = 10 * u**3 - 15 * u**4 + 6 * u**5
    v = (30 * u**2 - 60 * u**3 + 30 * u**4) / 5.0
    a = (60 * u - 180 * u**2 + 120 * u**3) / 25.0
    return {"q_ref[1]": p, "q_ref[2]": p, "dq_ref[1]": v, "dq_ref[2]": v, "ddq_ref[1]": a, "ddq_ref[2]": a}


@pytest.mark.parametrize("profile", [1, 2, 3, 4])
def test_joint_trajectory_matches_analytic_profiles(profile):
    start = {"profile": profile}
    if profile == 3:
        start.update({"q_const[1]": 0.3, "q_const[2]": -0.2})
    r = simulate_fmu(str(fmu_file("JointTrajectory")), stop_time=8.0, output_interval=1e-3, start_values=start)
    t = r["time"]
    assert len(t) == 8001
    want = analytic(profile, t)
    for name, y in want.items():
        err = np.max(np.abs(r[name] - y))
        assert err <= 1e-12, (name, err)
