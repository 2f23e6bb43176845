"""The co-simulation master on the real FMUs: wiring, reuse, clean-up, errors."""

from pathlib import Path

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, FmuCallError, ScenarioError, load_scenario, run_scenario
from astsmc_harness.core.scenario import Experiment

SHORT = Experiment(start=0.0, stop=1.0, step=1e-3, t_ss=0.5)


@pytest.fixture(scope="module")
def loop(dist):
    with ClosedLoop(dist) as lp:
        yield lp


def test_connections_are_made_by_name(loop):
    conns = {str(c) for c in loop.connections}
    expected = set()
    for j in (1, 2):
        for name in ("q_ref", "dq_ref", "ddq_ref"):
            expected.add(f"Trajectory.{name}[{j}] -> Controller.{name}[{j}]")
        for name in ("q", "dq"):
            expected.add(f"Plant.{name}[{j}] -> Controller.{name}[{j}]")
        expected.add(f"Controller.tau[{j}] -> Plant.tau[{j}]")
    assert conns == expected


def test_a_run_records_every_output_on_the_grid(loop):
    sc = load_scenario("5.2")
    res = run_scenario(loop, sc, "ASTSMC", experiment=SHORT, progress=False)
    t = res["time"]
    assert len(t) == SHORT.n_steps + 1 and t[0] == 0.0 and t[-1] == pytest.approx(1.0, abs=1e-12)
    for role, comp in loop.components.items():
        for name in comp.names("output"):
            assert f"{role}.{name}" in res
    # the controller sees the measured plant outputs and the reference: its e is q - q_ref
    e1 = res["Controller.e[1]"]
    assert np.allclose(e1, res["Plant.q[1]"] - res["Trajectory.q_ref[1]"], atol=1e-15)
    # the applied torque is the one the plant received: plant dynamics respond to it
    assert res["Plant.q[1]"][0] == pytest.approx(0.7)
    assert res["Trajectory.q_ref[1]"][0] == pytest.approx(0.5)
    assert res.meta["parameters"]["Controller"]["controller"] == 1


def test_reset_gives_the_same_run_again(loop):
    sc = load_scenario("5.2")
    a = run_scenario(loop, sc, "ASTSMC", experiment=SHORT, progress=False)
    b = run_scenario(
        loop, sc, "ASTSMC", {"Controller.sigma": 0.2, "Plant.q0": [0.1, 0.1]}, experiment=SHORT, progress=False
    )
    c = run_scenario(loop, sc, "ASTSMC", experiment=SHORT, progress=False)
    assert not np.array_equal(a["Plant.q_true[1]"], b["Plant.q_true[1]"])
    for name in a.names:
        assert np.array_equal(a[name], c[name]), name


def test_reset_restores_the_fmu_defaults_of_parameters_not_set(loop):
    exp = SHORT
    loop.run(exp, {"Controller": {"sigma": 0.3}}, progress=False)
    res = loop.run(exp, {}, progress=False)
    assert "sigma" not in res.meta["parameters"].get("Controller", {})
    sigma = loop.components["Controller"].get_values(["sigma"])["sigma"]
    start = float(loop.components["Controller"].variables["sigma"].start)
    assert sigma == start


def test_jacobi_lags_one_step_behind_gauss_seidel(loop):
    sc = load_scenario("5.2")
    gs = run_scenario(loop, sc, "ASTSMC", experiment=SHORT, progress=False)
    ja = run_scenario(loop, sc, "ASTSMC", experiment=SHORT, master="jacobi", progress=False)
    diff = np.max(np.abs(gs["Plant.q_true[1]"] - ja["Plant.q_true[1]"]))
    assert 0 < diff < 1e-2
    # at t0 both start from consistent values: the same torque
    assert ja["Controller.tau[1]"][0] == gs["Controller.tau[1]"][0]


def test_unknown_parameter_names_the_component_and_suggests(loop):
    with pytest.raises(ScenarioError, match=r"Controller .*sigm"):
        loop.run(SHORT, {"Controller": {"sigm": 0.1}}, progress=False)
    with pytest.raises(ScenarioError, match="not one of the items"):
        loop.run(SHORT, {"Controller": {"controller": "PID"}}, progress=False)


def test_an_invalid_parameter_raises_naming_fmu_call_and_status(dist):
    with ClosedLoop(dist) as lp:
        with pytest.raises(FmuCallError) as info:
            lp.run(SHORT, {"Plant": {"m1": -1.0}}, progress=False)
        err = info.value
        assert err.component == "Plant" and err.model == "TwoLinkArm"
        assert err.status in (2, 3, 4) and err.function.startswith("fmi2")
        assert "m1" in str(err)
        # the same loop still works after the failure (reset)
        res = lp.run(SHORT, {}, progress=False)
        assert np.isfinite(res["Plant.q_true[1]"]).all()


def test_a_failing_step_names_the_time(dist):
    with ClosedLoop(dist) as lp:
        lp.run(SHORT, {}, progress=False)
        comp = lp.components["Trajectory"]
        lp.components["Trajectory"].reset()
        comp.setup(0.0, None)
        comp.enter_initialization()
        comp.exit_initialization()
        with pytest.raises(FmuCallError) as info:
            comp.stepper()(3.25, 1e-3)  # not the time the FMU has reached
        assert info.value.time == 3.25 and "t = 3.25 s" in str(info.value)
        assert info.value.function == "fmi2DoStep"
        # each instance's log holds its own messages only
        assert any("3.25" in m for m in comp.log)
        assert not any("3.25" in m for m in lp.components["Plant"].log)


def test_extraction_folders_are_removed(dist):
    lp = ClosedLoop(dist)
    dirs = [c.unzipdir for c in lp.components.values()]
    assert all(Path(d).is_dir() for d in dirs)
    lp.run(SHORT, {}, progress=False)
    lp.close()
    assert not any(Path(d).exists() for d in dirs)


def test_missing_fmu_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="build-fmu.sh"):
        ClosedLoop(tmp_path)


def test_fmpy_default_logging_still_works_after_a_loop_is_gone(dist, capfd):
    """fmpy's logger proxy keeps one process-wide Python logger: the harness must not leave a
    dangling one behind (that crashed the next fmpy user with default callbacks)."""
    import gc

    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    lp = ClosedLoop(dist)
    lp.run(SHORT, {}, progress=False)
    lp.close()
    del lp
    gc.collect()
    path = dist / "TwoLinkArm.fmu"
    md = read_model_description(str(path))
    unzip = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    vr = next(v.valueReference for v in md.modelVariables if v.name == "m1")
    fmu.setReal([vr], [-1.0])
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()
    import shutil

    shutil.rmtree(unzip, ignore_errors=True)
    assert "m1" in capfd.readouterr().out  # printed by fmpy's default logger
