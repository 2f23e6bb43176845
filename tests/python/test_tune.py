"""Gain tuning (Optuna) and global sensitivity (SALib) on the sweep machinery; cluster back-ends.

Tiny budgets: a few trials of 2 draws of 0.3 s runs of 5.2, serially unless the test is about
the cluster. Checked: the port of the gain condition (11) against the controller FMU's own
``gain_condition_ok``; reproducibility from a seed; resuming after an interrupted batch and
after raising the number of trials gives the trials of one uninterrupted session; the constraint
handling; held-out draws are not the tuning draws; the tuned scenario file; the Sobol indices of
a parameter the run does not use are exactly 0; the Slurm/PBS job scripts; the same study file
(with a ``[cluster]`` table) runs unchanged on a LocalCluster.
"""

from __future__ import annotations

import math
import sys

import pytest
from helpers import trial_record, tune_cut_in_second_batch

from astsmc_harness.core import gain_condition as gc
from astsmc_harness.core.scenario import load_scenario
from astsmc_harness.studies.sweep import StudyError, read_results, run_study, study_from_dict
from astsmc_harness.studies.tuning import (
    best_trial,
    result_of,
    tune,
    tune_study_from_dict,
    tuned_scenario_text,
    validate,
)

STOP = 0.3


def tune_data(**tune_changes) -> dict:
    data = {
        "study": {
            "name": "tt",
            "scenario": "5.2",
            "runs": ["ASTSMC", {"name": "CTC_PD", "set": {"Controller.controller": "CTC_PD"}}],
        },
        "experiment": {"stop": STOP, "t_ss": 0.15},
        "montecarlo": {
            "draws": 2,
            "seed": 5,
            "seed_parameter": "Plant.seed",
            "parameters": {
                "Plant.m2": {"dist": "uniform", "low": 1.2, "high": 1.8},
                "Plant.noise_q": {"dist": "uniform", "low": 0.0, "high": 1e-3},
            },
        },
        "output": {"metrics": ["rms_e_ss", "tv_tau"]},
        "tune": {
            "run": "ASTSMC",
            "trials": 4,
            "parallel": 2,
            "seed": 3,
            "startup_trials": 2,
            "parameters": {
                "Controller.k1": {"low": 0.2, "high": 5.0, "log": True},
                "Controller.k4": {"low": 0.5, "high": 20.0, "log": True},
                "Controller.sigma": {"low": 0.01, "high": 0.2},
            },
        },
        "validation": {"draws": 2, "seed": 6},
    }
    data["tune"].update(tune_changes)
    return data


# ----- the gain condition (11) ---------------------------------------------------------------


def test_gain_condition_port_agrees_with_the_controller_fmu(tmp_path, dist):
    sets = {  # 9 k1² k2² + 8 k2² k3 < 4 k3 k4 per joint
        "table1": {},  # all 1: 17 >= 4
        "holds": {"Controller.k4": 5.0},  # 17 < 20
        "just_fails": {"Controller.k4": 4.2},  # 17 >= 16.8
        "small": {"Controller.k1": 0.5, "Controller.k2": 0.5, "Controller.k4": 2.0},  # 2.5625 < 8
        "joint2_fails": {"Controller.k4": 5.0, "Controller.k4[2]": 1.0},
        "big_k1": {"Controller.k1": 3.0, "Controller.k4": 40.0},  # 89 < 160
        "big_k1_fails": {"Controller.k1": 3.0, "Controller.k4": 20.0},  # 89 >= 80
    }
    study = study_from_dict(
        {
            "study": {
                "name": "gc",
                "scenario": "5.2",
                "runs": [{"name": n, "run": "ASTSMC", "set": s} for n, s in sets.items()],
            },
            "experiment": {"stop": 0.01, "t_ss": 0.0},
            "output": {"metrics": ["gain_condition_ok"]},
        }
    )
    s = run_study(study, tmp_path, serial=True, progress=False, fmu_dir=dist)
    rows = {r["run"]: r for r in read_results(s.results)}
    ported = {p.run: gc.holds(gc.condition(p.parameters["Controller"])) for p in study.points()}
    fmu = {n: bool(rows[n]["gain_condition_ok"]) for n in sets}
    assert fmu == ported
    assert sorted(n for n, v in fmu.items() if v) == ["big_k1", "holds", "small"]  # both sides are covered
    joints = gc.condition(next(p for p in study.points() if p.run == "joint2_fails").parameters["Controller"])
    assert [j.holds for j in joints] == [True, False]
    assert gc.margin(joints) == pytest.approx((17 - 4) / 4)


# ----- the search --------------------------------------------------------------------------------


def test_same_seed_same_trials_and_another_seed_other_trials(tmp_path, dist):
    a = tune(tune_study_from_dict(tune_data()), tmp_path / "a", serial=True, fmu_dir=dist, progress=False)
    b = tune(tune_study_from_dict(tune_data()), tmp_path / "b", serial=True, fmu_dir=dist, progress=False)
    c = tune(tune_study_from_dict(tune_data(seed=4)), tmp_path / "c", serial=True, fmu_dir=dist, progress=False)
    assert len(a.trials) == 4 and all(t.state.name == "COMPLETE" for t in a.trials)
    assert trial_record(a.trials) == trial_record(b.trials)
    # trial 0 is the scenario's own gains (enqueued) in every study; the sampled ones differ
    assert a.trials[0].params == {"Controller.k1": 1.0, "Controller.k4": 1.0, "Controller.sigma": 0.05}
    assert c.trials[0].params == a.trials[0].params
    assert [t.params for t in c.trials[1:]] != [t.params for t in a.trials[1:]]
    # every trial is its draws' runs in the sweep results: 4 trials x 2 draws
    rows = read_results(tmp_path / "a" / "runs" / "results.csv")
    assert sorted({r["run"] for r in rows}) == ["t00000", "t00001", "t00002", "t00003"]
    assert len(rows) == 8


def test_resume_after_an_interrupted_batch_and_more_trials_equal_one_session(tmp_path, dist, monkeypatch):
    whole = tune(
        tune_study_from_dict(tune_data(trials=6)), tmp_path / "whole", serial=True, fmu_dir=dist, progress=False
    )
    tune_cut_in_second_batch(monkeypatch, tune_study_from_dict(tune_data(trials=4)), tmp_path / "cut", dist)
    import optuna

    stored = optuna.load_study(study_name="tt", storage=f"sqlite:///{tmp_path / 'cut' / 'optuna.db'}").trials
    assert [t.state.name for t in stored] == ["COMPLETE", "COMPLETE", "RUNNING", "RUNNING"]
    resumed = tune(
        tune_study_from_dict(tune_data(trials=4)), tmp_path / "cut", serial=True, fmu_dir=dist, progress=False
    )
    assert resumed.ran_trials == 2  # only the two left running
    more = tune(tune_study_from_dict(tune_data(trials=6)), tmp_path / "cut", serial=True, fmu_dir=dist, progress=False)
    assert more.ran_trials == 2
    assert trial_record(more.trials) == trial_record(whole.trials)
    # nothing left: a rerun runs nothing and the rows are not duplicated
    again = tune(tune_study_from_dict(tune_data(trials=6)), tmp_path / "cut", serial=True, fmu_dir=dist, progress=False)
    assert again.ran_trials == 0
    rows = read_results(tmp_path / "cut" / "runs" / "results.csv", latest=False)
    assert len(rows) == 12 and len({r["run_id"] for r in rows}) == 12


def test_a_changed_study_is_refused_for_the_same_storage(tmp_path, dist):
    tune(tune_study_from_dict(tune_data(trials=2)), tmp_path, serial=True, fmu_dir=dist, progress=False)
    changed = tune_data(trials=2)
    changed["tune"]["parameters"]["Controller.k1"]["high"] = 6.0
    with pytest.raises(StudyError, match="another version of the study"):
        tune(tune_study_from_dict(changed), tmp_path, serial=True, fmu_dir=dist, progress=False)


def test_constraint_mode_gives_optuna_the_margin_and_picks_a_feasible_best(tmp_path, dist):
    # k2 = k3 = 1: (11) holds iff 9 k1² + 8 < 4 k4; the box has both sides (all 6 trials are TPE's random start-up)
    ts = tune_study_from_dict(tune_data(trials=6, gain_condition="constraint", startup_trials=10))
    s = tune(ts, tmp_path / "c", serial=True, fmu_dir=dist, progress=False)
    holds = {t.number: t.params["Controller.k1"] ** 2 * 9 + 8 < 4 * t.params["Controller.k4"] for t in s.trials}
    assert {t.number: result_of(t)["condition_holds"] for t in s.trials} == holds
    assert {t.number: result_of(t)["fmu_gain_condition_ok"] for t in s.trials} == holds  # the FMU agrees
    assert any(holds.values()) and not all(holds.values())
    for t in s.trials:
        assert t.system_attrs["constraints"] == [result_of(t)["condition_margin"]]
        assert (result_of(t)["condition_margin"] <= 0) == holds[t.number]
    assert s.best_feasible and holds[s.best.number]
    assert s.best.value == min(t.value for t in s.trials if holds[t.number])

    r = tune(
        tune_study_from_dict(tune_data(trials=6, gain_condition="report", startup_trials=10)),
        tmp_path / "r",
        serial=True,
        fmu_dir=dist,
        progress=False,
    )
    assert all("constraints" not in t.system_attrs for t in r.trials)
    assert r.best.value == min(t.value for t in r.trials)


def test_best_trial_prefers_feasible_only_in_constraint_mode():
    from optuna.distributions import FloatDistribution
    from optuna.trial import TrialState, create_trial

    dist_ = {"Controller.k4": FloatDistribution(0.5, 20.0)}
    t_bad = create_trial(
        value=0.1, params={"Controller.k4": 1.0}, distributions=dist_, user_attrs={"result": {"condition_holds": False}}
    )
    t_ok = create_trial(
        value=0.2, params={"Controller.k4": 5.0}, distributions=dist_, user_attrs={"result": {"condition_holds": True}}
    )
    t_fail = create_trial(state=TrialState.FAIL, params={"Controller.k4": 9.0}, distributions=dist_)
    ts = tune_study_from_dict(tune_data())
    assert best_trial(ts, [t_bad, t_ok, t_fail]) == (t_ok, True)
    assert best_trial(ts, [t_bad, t_fail]) == (t_bad, False)  # none feasible: the best overall, said so
    ts.gain_condition = "report"
    assert best_trial(ts, [t_bad, t_ok, t_fail]) == (t_bad, False)


def test_study_file_errors():
    with pytest.raises(StudyError, match="tuning seed"):
        tune_study_from_dict({**tune_data(), "validation": {"draws": 2, "seed": 5}})
    with pytest.raises(StudyError, match="gain_condition"):
        tune_study_from_dict(tune_data(gain_condition="maybe"))
    with pytest.raises(StudyError, match="unknown keys"):
        tune_study_from_dict(tune_data(budget=3))
    bad = tune_data()
    bad["tune"]["parameters"]["Controller.k1"] = {"low": 2.0, "high": 1.0}
    with pytest.raises(StudyError, match="low < high"):
        tune_study_from_dict(bad)


# ----- validation and the tuned scenario ----------------------------------------------------


def test_held_out_validation_and_the_tuned_scenario(tmp_path, dist):
    ts = tune_study_from_dict(tune_data(trials=2))
    s = tune(ts, tmp_path, serial=True, fmu_dir=dist, progress=False)
    v = validate(ts, s.best.params, tmp_path, {"serial": True, "fmu_dir": dist})
    assert v["runs"] == ["ASTSMC-tuned", "ASTSMC", "CTC_PD"]
    held = read_results(tmp_path / "validation" / "results.csv")
    tuning = read_results(tmp_path / "runs" / "results.csv")
    assert {r["seed"] for r in held}.isdisjoint({r["seed"] for r in tuning})
    # the tuned gains on the tuning draws give exactly the best trial's cost
    assert v["tuning"]["ASTSMC-tuned"]["cost"] == s.best.value
    assert v["tuning"]["ASTSMC"]["cost"] == s.trials[0].value  # trial 0: the defaults
    assert set(v["held_out"]) == {"ASTSMC-tuned", "ASTSMC", "CTC_PD"}
    assert isinstance(v["verdict"]["helped"], bool)

    path = tmp_path / "tuned.toml"
    path.write_text(tuned_scenario_text(ts, s.best.params), encoding="utf-8")
    sc = load_scenario(path)
    assert sc.id == "5.2-tuned-ASTSMC"
    for key, value in s.best.params.items():
        name = key.split(".", 1)[1]
        got = sc.parameters["Controller"][name]
        assert got == (value if name == "sigma" else [value, value])
    assert sc.run("ASTSMC-tuned").set == {"Controller.controller": "ASTSMC"}
    assert sc.parameters["Controller"]["k2"] == [1.0, 1.0]  # untouched gains kept


# ----- sensitivity ------------------------------------------------------------------------------


def test_sobol_indices_of_an_unused_parameter_are_zero(tmp_path, dist):
    from astsmc_harness.studies.sensitivity import analyze, run_sample, sensitivity_study_from_dict

    data = tune_data()
    data["sensitivity"] = {
        "n": 4,
        "seed": 2,
        "metrics": ["e_ss", "tv_per_s", "cost"],
        "parameters": {
            "Plant.disturbance_scale": {"low": 0.0, "high": 2.0},
            "Controller.anftsmc_h": {"low": 1.0, "high": 9.0},  # ANFTSMC's: ASTSMC does not read it
        },
    }
    ss = sensitivity_study_from_dict(data)
    assert ss.n_runs == 16
    s = run_sample(ss, tmp_path, serial=True, fmu_dir=dist, progress=False)
    assert s.ran == 16 and s.failed == 0
    res = analyze(ss, tmp_path)
    for m in ("e_ss", "tv_per_s", "cost"):
        v = res["metrics"][m]
        assert v["ST"][1] == 0.0 and v["S1"][1] == 0.0
        assert v["ST"][0] > 0.0  # the disturbance scale moves every metric
    again = run_sample(ss, tmp_path, serial=True, fmu_dir=dist, progress=False)
    assert again.ran == 0 and analyze(ss, tmp_path) == res


def test_sensitivity_needs_a_power_of_two():
    from astsmc_harness.studies.sensitivity import sensitivity_study_from_dict

    data = tune_data()
    data["sensitivity"] = {
        "n": 6,
        "parameters": {"Plant.m2": {"low": 1.0, "high": 2.0}, "Controller.k1": {"low": 0.5, "high": 2.0}},
    }
    with pytest.raises(StudyError, match="power of 2"):
        sensitivity_study_from_dict(data)


# ----- cluster back-ends ---------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["slurm", "pbs"])
def test_job_script_of_the_study_cluster_table(kind, repo_root):
    from astsmc_harness.studies.cluster import job_script
    from astsmc_harness.studies.tuning import load_tune_study

    spec = dict(load_tune_study("tune-2link").cluster, scheduler_host="127.0.0.1")
    text = job_script(kind, spec)
    lines = text.splitlines()
    if kind == "slurm":
        for d in ("#SBATCH -p compute", "#SBATCH --cpus-per-task=8", "#SBATCH -t 00:30:00"):
            assert d in lines
        assert any(line.startswith("#SBATCH --mem=") for line in lines)
    else:
        assert "#PBS -q compute" in lines and "#PBS -l walltime=00:30:00" in lines
        assert any(line.startswith("#PBS -l select=1:ncpus=8:mem=") for line in lines)
    # The workers import the harness installed in this interpreter's venv: no path tricks.
    assert not any("PYTHONPATH" in line for line in lines)
    worker = next(line for line in lines if "dask_worker" in line)
    assert worker.startswith(sys.executable)
    assert "tcp://127.0.0.1:" in worker
    assert "--nthreads 1" in worker and "--nworkers 8" in worker  # one thread per process, cores processes


def test_unknown_cluster_keys_are_refused():
    data = tune_data()
    data["cluster"] = {"cores": 4, "wallclock": "1:00:00"}
    with pytest.raises(StudyError, match="unknown keys"):
        tune_study_from_dict(data)


def test_the_hpc_study_file_runs_unchanged_on_a_local_cluster(tmp_path, dist):
    from astsmc_harness.__main__ import main

    out = tmp_path / "out"
    code = main(
        [
            "tune",
            "tune-2link",
            "--cluster",
            "local",
            "--workers",
            "1",
            "--trials",
            "2",
            "--stop",
            str(STOP),
            "--draws",
            "1",
            "--no-validate",
            "--out",
            str(out),
            "--fmu-dir",
            str(dist),
        ]
    )
    assert code == 0
    rows = read_results(out / "runs" / "results.csv")
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows)
    assert {r["worker"] for r in rows} != {"local"}  # ran on a Dask worker, not in this process
    figs = out / "figures"
    for name in ("summary.md", "search.png", "trials.csv", "5.2-robustness-tuned-ASTSMC.toml"):
        assert (figs / name).is_file(), name
    assert "REDUCED STUDY" in (figs / "summary.md").read_text(encoding="utf-8")
    assert math.isfinite(float((figs / "trials.csv").read_text().splitlines()[1].split(",")[2]))
