"""Gain tuning on a robot's FMUs (dist/Panda/): per-joint gains that the scenario leaves at the
FMU's defaults, with tiny budgets (2 trials of 2 draws of 0.5 s runs of beyond-panda, serially).

Checked: trial 0 is the robot FMU's own gains (k4 = 5, not Table 1's 1), so that the defaults
are the baseline even though the scenario names no gain; the port of (11) sees the FMU's values
for the joints that are not tuned and agrees with the FMU's ``gain_condition_ok``; the same seed
gives the same trials, and a session interrupted in its second batch, resumed, equals one
session; the held-out validation judges (11) for the default gains; the tuned scenario writes
whole per-joint arrays (tuned elements, the FMU's values elsewhere) into its
``[parameters.Controller]``, not into the table that precedes the appended keys; the cost's
weights of a sensitivity study without ``[tune]``.
"""

from __future__ import annotations

import pytest
from helpers import trial_record, tune_cut_in_second_batch

from astsmc_harness.core import gain_condition as gc
from astsmc_harness.core.paths import dist_dir, fmu_paths
from astsmc_harness.core.scenario import load_scenario
from astsmc_harness.studies import tuning as tune_mod
from astsmc_harness.studies.sweep import StudyError, read_results
from astsmc_harness.studies.tuning import (
    load_fmu_defaults,
    result_of,
    tune,
    tune_study_from_dict,
    tuned_scenario_text,
    validate,
)

STOP = 0.5
TUNED = ("Controller.k2[7]", "Controller.k4[1]", "Controller.k4[7]", "Controller.sigma")


@pytest.fixture(scope="module")
def panda_dist():
    paths = fmu_paths(dist_dir(), "Panda")
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        pytest.fail(f"missing robot FMUs: {', '.join(missing)} — build them with ./build-fmu.sh", pytrace=False)
    return dist_dir()


def panda_data(**tune_changes) -> dict:
    data = {
        "study": {
            "name": "tt-panda",
            "scenario": "beyond-panda",
            "runs": ["ASTSMC", "CTC_PD"],
        },
        "experiment": {"stop": STOP, "t_ss": 0.25},
        "montecarlo": {
            "draws": 2,
            "seed": 5,
            "seed_parameter": "Plant.seed",
            "parameters": {
                "Plant.payload_mass": {"dist": "uniform", "low": 1.0, "high": 3.0},
                "Plant.disturbance_phase[2]": {"dist": "uniform", "low": 0.0, "high": 6.28},
                "Plant.noise_q": {"dist": "uniform", "low": 0.0, "high": 1e-4},
            },
        },
        "output": {"metrics": ["rms_e_ss", "tv_tau", "sat_time"]},
        "tune": {
            "run": "ASTSMC",
            "trials": 2,
            "parallel": 1,
            "seed": 3,
            "startup_trials": 2,
            "parameters": {
                "Controller.k2[7]": {"low": 0.5, "high": 2.0, "log": True},
                "Controller.k4[1]": {"low": 0.5, "high": 15.0, "log": True},  # both sides of (11)
                "Controller.k4[7]": {"low": 0.5, "high": 15.0, "log": True},
                "Controller.sigma": {"low": 0.005, "high": 0.2, "log": True},
            },
            "cost": {"tv_tau": 4e-6},
        },
        "validation": {"draws": 2, "seed": 6},
    }
    data["tune"].update(tune_changes)
    return data


def test_trial_zero_is_the_robot_fmus_gains_and_the_seed_reproduces_the_trials(tmp_path, panda_dist):
    a = tune(tune_study_from_dict(panda_data()), tmp_path / "a", serial=True, fmu_dir=panda_dist, progress=False)
    b = tune(tune_study_from_dict(panda_data()), tmp_path / "b", serial=True, fmu_dir=panda_dist, progress=False)
    c = tune(tune_study_from_dict(panda_data(seed=4)), tmp_path / "c", serial=True, fmu_dir=panda_dist, progress=False)
    assert [t.state.name for t in a.trials] == ["COMPLETE", "COMPLETE"]
    # the scenario sets no gain: the defaults are the FMU's (k4 = 5 on every joint, sigma = 0.05)
    assert a.trials[0].params == {
        "Controller.k2[7]": 1.0,
        "Controller.k4[1]": 5.0,
        "Controller.k4[7]": 5.0,
        "Controller.sigma": 0.05,
    }
    assert result_of(a.trials[0])["condition_holds"] is True  # 17 < 20 on every joint
    assert trial_record(a.trials) == trial_record(b.trials)
    assert c.trials[0].params == a.trials[0].params and c.trials[1].params != a.trials[1].params
    rows = read_results(tmp_path / "a" / "runs" / "results.csv")
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert all(f"rms_e_ss[{j}]" in rows[0] for j in range(1, 8))  # the cost sums 7 joints


def test_the_port_of_11_uses_the_fmus_gains_where_a_joint_is_not_tuned(tmp_path, panda_dist):
    ts = tune_study_from_dict(panda_data(trials=1))
    defaults = load_fmu_defaults(ts, panda_dist)
    assert defaults["Controller"]["k4"] == [5.0] * 7 and defaults["Controller"]["k1"] == [1.0] * 7
    # joint 7 fails (11) with k4[7] = 1 (17 >= 4); joints 2-6 keep the FMU's k4 = 5 and hold
    joints = gc.condition(tune_mod.with_fmu_defaults(ts, "Controller", {"k4[7]": 1.0}))
    assert [j.holds for j in joints] == [True] * 6 + [False]
    # against the FMU itself, on gain sets on both sides
    data = panda_data(trials=3, startup_trials=3)
    data["montecarlo"]["draws"] = 1
    s = tune(tune_study_from_dict(data), tmp_path, serial=True, fmu_dir=panda_dist, progress=False)
    port = [result_of(t)["condition_holds"] for t in s.trials]
    fmu = [result_of(t)["fmu_gain_condition_ok"] for t in s.trials]
    assert port == fmu
    assert port[0] is True and False in port  # both sides were sampled (k4 in [0.5, 15])


def test_an_interrupted_session_resumed_equals_one_session(tmp_path, panda_dist, monkeypatch):
    whole = tune(
        tune_study_from_dict(panda_data()), tmp_path / "whole", serial=True, fmu_dir=panda_dist, progress=False
    )
    tune_cut_in_second_batch(monkeypatch, tune_study_from_dict(panda_data()), tmp_path / "cut", panda_dist)
    resumed = tune(
        tune_study_from_dict(panda_data()), tmp_path / "cut", serial=True, fmu_dir=panda_dist, progress=False
    )
    assert resumed.ran_trials == 1  # the trial left running
    assert trial_record(resumed.trials) == trial_record(whole.trials)
    again = tune(tune_study_from_dict(panda_data()), tmp_path / "cut", serial=True, fmu_dir=panda_dist, progress=False)
    assert again.ran_trials == 0
    assert len(read_results(tmp_path / "cut" / "runs" / "results.csv", latest=False)) == 4


def test_validation_and_the_tuned_scenario_on_the_robot(tmp_path, panda_dist):
    ts = tune_study_from_dict(panda_data())
    s = tune(ts, tmp_path, serial=True, fmu_dir=panda_dist, progress=False)
    v = validate(ts, s.best.params, tmp_path, {"serial": True, "fmu_dir": panda_dist})
    assert v["runs"] == ["ASTSMC-tuned", "ASTSMC", "CTC_PD"]
    assert v["held_out"]["ASTSMC"]["condition_holds"] is True  # the FMU's gains, judged
    assert v["held_out"]["CTC_PD"]["condition_holds"] is None
    assert v["tuning"]["ASTSMC-tuned"]["cost"] == s.best.value
    assert v["tuning"]["ASTSMC"]["cost"] == s.trials[0].value

    best = {"Controller.k2[7]": 1.5, "Controller.k4[1]": 7.0, "Controller.k4[7]": 9.0, "Controller.sigma": 0.02}
    path = tmp_path / "tuned.toml"
    path.write_text(tuned_scenario_text(ts, best), encoding="utf-8")
    sc = load_scenario(path)
    assert sc.id == "beyond-panda-tuned-ASTSMC" and sc.robot == "Panda"
    ctrl = sc.parameters["Controller"]
    assert ctrl["k4"] == [7.0, 5.0, 5.0, 5.0, 5.0, 5.0, 9.0]  # tuned elements, the FMU's 5 elsewhere
    assert ctrl["k2"] == [1.0] * 6 + [1.5]
    assert ctrl["sigma"] == 0.02
    assert ctrl["tau_max"] == [87.0] * 4 + [12.0] * 3  # the scenario's own values kept
    # the keys the scenario lacked are in [parameters.Controller], not in the [[runs]] after it
    assert sc.run("CTC_PD").set == {"Controller.controller": "CTC_PD"}
    assert sc.run("ASTSMC-tuned").set == {"Controller.controller": "ASTSMC"}


def test_two_elements_of_one_array_in_the_tuned_scenario(tmp_path, dist):
    # 5.2 sets k1 = [1, 1]: both elements tuned give one flat array
    data = panda_data()
    data["study"] = {"name": "tt2", "scenario": "5.2", "runs": ["ASTSMC"]}
    data["montecarlo"]["parameters"] = {"Plant.m2": {"dist": "uniform", "low": 1.2, "high": 1.8}}
    data["tune"]["parameters"] = {
        "Controller.k1[1]": {"low": 0.2, "high": 5.0},
        "Controller.k1[2]": {"low": 0.2, "high": 5.0},
    }
    ts = tune_study_from_dict(data)
    load_fmu_defaults(ts, dist)
    path = tmp_path / "tuned.toml"
    path.write_text(tuned_scenario_text(ts, {"Controller.k1[1]": 0.4, "Controller.k1[2]": 2.5}), encoding="utf-8")
    assert load_scenario(path).parameters["Controller"]["k1"] == [0.4, 2.5]


def test_sensitivity_cost_weights_without_a_tune_table():
    from astsmc_harness.studies.sensitivity import sensitivity_study_from_dict

    data = panda_data()
    del data["tune"], data["validation"]
    data["sensitivity"] = {
        "n": 4,
        "metrics": ["cost"],
        "cost": {"tv_tau": 4e-6, "sat_time": 0.1},
        "parameters": {"Controller.k1": {"low": 0.5, "high": 2.0}, "Plant.payload_mass": {"low": 0.0, "high": 3.0}},
    }
    ss = sensitivity_study_from_dict(data)
    assert ss.cost.weights == {"rms_e_ss": 1.0, "tv_tau": 4e-6, "sat_time": 0.1}
    with pytest.raises(StudyError, match="unknown keys"):
        sensitivity_study_from_dict({**data, "sensitivity": {**data["sensitivity"], "cost": {"tv": 1.0}}})
    with pytest.raises(StudyError, match="not both"):
        sensitivity_study_from_dict({**panda_data(), "sensitivity": data["sensitivity"]})


def test_a_trials_cost_does_not_depend_on_the_order_its_runs_finished():
    # e_ss 0.1, 0.2, 0.3 (one joint): (0.1 + 0.2) + 0.3 != 0.1 + (0.3 + 0.2) in floating point
    ts = tune_study_from_dict(panda_data())
    rows = [
        {"run": "t00000", "draw": d, "status": "ok", "rms_e_ss[1]": e, "tv_tau[1]": 0.0, "sat_time[1]": 0.0}
        for d, e in enumerate((0.1, 0.2, 0.3))
    ]
    forward = tune_mod.run_costs(ts, rows)["t00000"]
    backward = tune_mod.run_costs(ts, rows[::-1])["t00000"]
    assert (0.1 + 0.2) + 0.3 != 0.1 + (0.3 + 0.2)  # the test can tell the orders apart
    assert forward["cost"] == backward["cost"] and forward["draws"] == backward["draws"] == [0, 1, 2]
