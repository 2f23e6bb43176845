"""Scenario files and value parsing (no FMU needed)."""

import math

import pytest

from astsmc_harness.core.errors import ScenarioError
from astsmc_harness.core.scenario import (
    list_scenarios,
    load_scenario,
    make_experiment,
    merge_overrides,
    scenario_from_dict,
    split_key,
)
from astsmc_harness.core.values import number, parse_cli_value


def test_every_section_5_scenario_is_there():
    ids = [s.id for s in list_scenarios() if s.robot is None]
    assert ids == ["5.1", "5.2", "5.3", "5.4"]
    # and the N-joint arms beyond the paper (tests/python/test_harness_robots.py)
    assert {s.id: s.robot for s in list_scenarios() if s.robot} == {
        "beyond-panda": "Panda",
        "beyond-puma560": "Puma560",
        "beyond-panda-saturation": "Panda",
        "beyond-puma560-saturation": "Puma560",
        "beyond-ur5-saturation": "UR5",
    }


def test_robot_scenarios_have_runs_and_an_ssp_run():
    for sc in list_scenarios():
        if sc.kind != "closed_loop":
            continue
        assert sc.runs and sc.ssp.get("run")
        assert sc.experiment.step == 1e-3 and sc.experiment.n_steps == round(sc.experiment.stop / 1e-3)
        for claim in sc.claims:
            assert claim.get("kind") and claim.get("text")


def test_lookup_by_id_and_by_stem():
    assert load_scenario("5.2").slug == load_scenario("5.2-robustness").slug
    with pytest.raises(ScenarioError):
        load_scenario("9.9")


def test_run_parameters_precedence():
    sc = load_scenario("5.3")
    p = sc.run_parameters("law40_noise", {"Plant.noise_q": 2e-3, "controller.sigma": 0.1})
    assert p["Controller"]["adaptive_law"] == "ref29_eq40"
    assert p["Plant"]["noise_q"] == 2e-3  # override beats the run's set
    assert p["Controller"]["sigma"] == 0.1  # component names are case-insensitive
    assert sc.parameters["Plant"]["noise_q"] == 0.0  # the scenario itself is untouched


def test_sweeps_and_claims_reference_existing_runs():
    sc = load_scenario("5.2")
    sw = sc.sweeps[0]
    assert sw.parameter == "Controller.sigma" and 0.05 in sw.values
    assert set(sw.runs + sw.baseline) <= {r.name for r in sc.runs}


def test_split_key_and_overrides_errors():
    assert split_key("Controller.theta[1]") == ("Controller", "theta[1]")
    assert split_key("TwoLinkArm.q0") == ("Plant", "q0")
    with pytest.raises(ScenarioError):
        split_key("sigma")
    with pytest.raises(ScenarioError):
        split_key("Robotic.sigma")
    p = merge_overrides({}, {"Controller": {"sigma": 1.0}, "Plant.m1": 2.0}, "x")
    assert p == {"Controller": {"sigma": 1.0}, "Plant": {"m1": 2.0}}


def test_experiment_validation():
    with pytest.raises(ScenarioError):
        make_experiment({"stop": 1.0, "step": 0.3}, "e")  # not a whole number of steps
    with pytest.raises(ScenarioError):
        make_experiment({"stop": 1.0, "master": "newton"}, "e")
    with pytest.raises(ScenarioError):
        make_experiment({"stop": 1.0, "stepsize": 0.1}, "e")
    assert make_experiment({"stop": 2.0, "master": "Jacobi"}, "e").master == "jacobi"


def test_scenario_structure_errors():
    with pytest.raises(ScenarioError):
        scenario_from_dict({"scenario": {"title": "no id"}})
    with pytest.raises(ScenarioError):
        scenario_from_dict({"scenario": {"id": "x"}, "runs": [{"name": "a"}, {"name": "A"}]})
    with pytest.raises(ScenarioError):
        scenario_from_dict({"scenario": {"id": "x"}, "runz": []})


def test_numbers_from_text():
    assert number("pi/2") == pytest.approx(math.pi / 2)
    assert number("1/3") == pytest.approx(1 / 3)
    assert number("-2*pi**2") == pytest.approx(-2 * math.pi**2)
    assert number(3) == 3.0
    for bad in ("__import__('os')", "x + 1", "abs(2)", True):
        with pytest.raises(ScenarioError):
            number(bad)


def test_cli_values():
    assert parse_cli_value("0.2") == 0.2
    assert parse_cli_value("[0.1, 0.2]") == [0.1, 0.2]
    assert parse_cli_value("0.1,0.2") == [0.1, 0.2]
    assert parse_cli_value("ANFTSMC") == "ANFTSMC"
    assert parse_cli_value("pi/2") == "pi/2"
    assert parse_cli_value("true") is True
    assert parse_cli_value("3") == 3
