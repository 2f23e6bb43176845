"""Parameter studies on Dask (issue 7): same numbers as serial runs, failures recorded, resume.

Short runs (0.5 s of 5.2) keep this file at a few seconds of simulation; each LocalCluster
start costs a few seconds more.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from astsmc_harness.core.errors import ScenarioError
from astsmc_harness.studies.sweep import (
    STATUS_ERROR,
    STATUS_OK,
    BatchRunner,
    StudyError,
    read_results,
    run_study,
    study_from_dict,
)
from astsmc_harness.studies.sweep.columns import value
from astsmc_harness.studies.sweep.summary import write_summary

STOP = 0.5


def small_study(tmp_path, **changes) -> dict:
    """2 controllers x 2 sigma x 2 draws = 8 runs of 0.5 s on scenario 5.2."""
    data = {
        "study": {"name": "t8", "scenario": "5.2", "runs": ["ASTSMC", "ANSMC"]},
        "experiment": {"stop": STOP, "t_ss": 0.25},
        "grid": {"Controller.sigma": [0.02, 0.1]},
        "montecarlo": {
            "draws": 2,
            "seed": 11,
            "seed_parameter": "Plant.seed",
            "parameters": {
                "Plant.noise_q": {"dist": "uniform", "low": 0.0, "high": 2e-3},
                "Controller.m1_nom": {"dist": "uniform", "low": 0.25, "high": 0.75},
            },
        },
        "output": {
            "metrics": ["rms_e", "rms_e_ss", "max_abs_e_ss", "tv_tau", "tau_sq", "L_final", "gain_condition_ok"]
        },
    }
    for key, val in changes.items():
        data[key] = val
    return data


def metric_columns(row: dict) -> dict:
    skip = {"sim_s", "run_s", "worker", "session"}
    return {k: v for k, v in row.items() if k not in skip}


# ----- study expansion (no FMU) ----------------------------------------------------------------


def test_draws_and_run_ids_do_not_depend_on_the_number_of_draws(tmp_path):
    small = study_from_dict(small_study(tmp_path))
    big_data = small_study(tmp_path)
    big_data["montecarlo"] = dict(big_data["montecarlo"], draws=5)
    big = study_from_dict(big_data)
    a = {p.run_id: p for p in small.points()}
    b = {p.run_id: p for p in big.points()}
    assert len(a) == 8 and len(b) == 20
    for rid, p in a.items():
        assert b[rid].values == p.values and b[rid].seed == p.seed and b[rid].digest == p.digest
    again = study_from_dict(small_study(tmp_path))
    assert [(p.run_id, p.digest, p.values) for p in again.points()] == [
        (p.run_id, p.digest, p.values) for p in small.points()
    ]
    # different draws differ, every controller sees the same draw (paired comparison)
    d0 = a["ASTSMC/g00000/d00000"]
    d1 = a["ASTSMC/g00000/d00001"]
    assert d0.values["Plant.noise_q"] != d1.values["Plant.noise_q"] and d0.seed != d1.seed
    assert a["ANSMC/g00000/d00000"].values == d0.values
    assert 0.0 <= d0.values["Plant.noise_q"] <= 2e-3 and 0.25 <= d0.values["Controller.m1_nom"] <= 0.75
    # the drawn seed reaches the plant, the grid value the controller
    assert d0.parameters["Plant"]["seed"] == d0.seed
    assert a["ASTSMC/g00001/d00000"].parameters["Controller"]["sigma"] == 0.1


def test_unknown_parameter_fails_before_running(tmp_path, dist):
    data = small_study(tmp_path, grid={"Controller.sigmaa": [0.1]})
    with pytest.raises(ScenarioError, match="sigma"):
        run_study(study_from_dict(data), tmp_path / "out", serial=True, progress=False)
    assert not (tmp_path / "out" / "results.csv").exists()


def test_joint_combination_of_metrics():
    row = {
        "rms_e_ss[1]": 3.0,
        "rms_e_ss[2]": 4.0,
        "tv_tau[1]": 1.5,
        "tv_tau[2]": 2.0,
        "max_abs_e_ss[1]": 0.1,
        "max_abs_e_ss[2]": 0.3,
        "run": "X",
    }
    assert value(row, "rms_e_ss") == 5.0  # RMS of the norm: sqrt(3² + 4²)
    assert value(row, "tv_tau") == 3.5
    assert value(row, "max_abs_e_ss") == 0.3
    assert value(row, "rms_e_ss[2]") == 4.0 and value(row, "run") == "X"


# ----- runs ------------------------------------------------------------------------------


def test_local_cluster_of_two_workers_gives_the_serial_numbers(tmp_path, dist):
    study = study_from_dict(small_study(tmp_path))
    serial = run_study(study, tmp_path / "serial", serial=True, progress=False)
    dask = run_study(study, tmp_path / "dask", workers=2, batch_size=2, progress=False)
    assert (serial.ran, dask.ran, dask.failed, dask.batches, dask.workers) == (8, 8, 0, 4, 2)
    a = {r["run_id"]: r for r in read_results(serial.results)}
    b = {r["run_id"]: r for r in read_results(dask.results)}
    assert sorted(a) == sorted(b) and len(a) == 8
    for rid in a:
        assert a[rid]["status"] == b[rid]["status"] == STATUS_OK, (a[rid]["error"], b[rid]["error"])
        assert metric_columns(b[rid]) == metric_columns(a[rid]), rid  # bit for bit: same FMUs, same inputs
        assert math.isfinite(a[rid]["rms_e_ss[1]"]) and a[rid]["tv_tau[2]"] > 0
    # the draws matter: two draws of the same controller and sigma differ
    assert a["ASTSMC/g00000/d00000"]["rms_e_ss[1]"] != a["ASTSMC/g00000/d00001"]["rms_e_ss[1]"]
    # FMUs extracted once per worker process, instances reused (fmi2Reset) for its other runs
    sessions = {r["session"] for r in b.values()}
    assert len(sessions) <= 2
    assert {r["worker"] for r in b.values()} <= {"0", "1", 0, 1}
    # both workers took part (4 tasks of 2 runs on 2 single-threaded workers)
    assert len({r["worker"] for r in b.values()}) == 2


def test_a_failing_run_is_a_row_with_its_error_and_the_next_run_is_unaffected(tmp_path, dist):
    data = small_study(tmp_path, grid={"Plant.m1": [-1.0, 0.5]})
    data["study"] = dict(data["study"], runs=["ASTSMC"])
    del data["montecarlo"]
    study = study_from_dict(data)
    # one task of both runs: the good run comes after the failure on the same worker
    res = run_study(study, tmp_path / "dask", workers=2, batch_size=2, progress=False)
    assert (res.ran, res.failed, res.batches) == (2, 1, 1)
    rows = {r["run_id"]: r for r in read_results(res.results)}
    bad, good = rows["ASTSMC/g00000"], rows["ASTSMC/g00001"]
    assert bad["status"] == STATUS_ERROR and bad["Plant.m1"] == -1.0
    assert "m1" in bad["error"] and "Plant" in bad["error"]
    assert bad["rms_e_ss[1]"] is None
    assert good["status"] == STATUS_OK and good["error"] is None
    # the good run equals the same run on fresh instances
    fresh = BatchRunner(
        {
            r: dist / n
            for r, n in (
                ("Trajectory", "JointTrajectory.fmu"),
                ("Controller", "SlidingModeController.fmu"),
                ("Plant", "TwoLinkArm.fmu"),
            )
        }
    )
    try:
        p = study.points()[1]
        ref = fresh.run_one(
            {"run_id": p.run_id, "parameters": p.parameters, "experiment": p.experiment, "metrics": study.metrics}
        )
    finally:
        fresh.close()
    assert ref["status"] == STATUS_OK
    for key in study.metric_columns(2):
        assert good[key] == ref[key], key


def test_resume_skips_done_runs_and_repairs_a_cut_line(tmp_path, dist):
    study = study_from_dict(small_study(tmp_path))
    out = tmp_path / "out"
    first = run_study(study, out, serial=True, progress=False, limit=3)
    assert (first.ran, first.skipped) == (3, 0)
    with open(out / "results.csv", "a") as f:  # a crash in the middle of a row
        f.write("ANSMC/g00001/d00001,deadbeef,ANS")
    second = run_study(study, out, serial=True, progress=False)
    assert (second.ran, second.skipped, second.total) == (5, 3, 8)
    third = run_study(study, out, serial=True, progress=False)
    assert (third.ran, third.skipped) == (0, 8)
    rows = read_results(out / "results.csv", latest=False)
    assert len(rows) == 8 and len({r["run_id"] for r in rows}) == 8


def test_failed_runs_are_done_unless_retried(tmp_path, dist):
    data = small_study(tmp_path, grid={"Plant.m1": [0.5, -1.0]})
    del data["montecarlo"]
    study = study_from_dict(data)
    out = tmp_path / "out"
    assert run_study(study, out, serial=True, progress=False).failed == 2  # ASTSMC and ANSMC with m1 = -1
    again = run_study(study, out, serial=True, progress=False)
    assert (again.ran, again.skipped) == (0, 4)
    retry = run_study(study, out, serial=True, progress=False, retry_failed=True)
    assert (retry.ran, retry.failed, retry.skipped) == (2, 2, 2)
    assert len(read_results(out / "results.csv", latest=False)) == 6  # reruns appended
    assert len(read_results(out / "results.csv")) == 4  # the last row per run id


def test_results_of_another_study_are_not_mixed_in(tmp_path, dist):
    out = tmp_path / "out"
    data = small_study(tmp_path)
    del data["montecarlo"]
    run_study(study_from_dict(data), out, serial=True, progress=False, limit=1)
    changed = small_study(tmp_path, set={"Plant.q0": [0.6, -0.1]})
    del changed["montecarlo"]
    with pytest.raises(StudyError, match="other parameters"):
        run_study(study_from_dict(changed), out, serial=True, progress=False)
    shorter = study_from_dict(data, stop=0.3)  # a reduced stop time is another study too
    assert shorter.reductions == {"stop": {"study": STOP, "used": 0.3}}
    with pytest.raises(StudyError, match="other parameters"):
        run_study(shorter, out, serial=True, progress=False)


def test_parameter_labels_carry_the_unit_the_manifest_gives():
    from astsmc_harness.studies.sweep.columns import label

    assert label("Controller.r", {"Controller.r": "1/s"}) == "Controller.r [1/s]"
    assert label("Controller.k1", {"Controller.r": "1/s"}) == "Controller.k1"  # dimensionless
    assert label("Controller.r") == "Controller.r"  # a manifest written before units were kept


def test_cli_writes_results_summary_and_figures(tmp_path, dist, monkeypatch):
    from astsmc_harness.__main__ import main
    from astsmc_harness.core import plot_style

    labels: dict[str, list[tuple[str, str]]] = {}
    save = plot_style.save_png

    def keep_labels(fig, path):
        labels[Path(path).name] = [
            (ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes if ax.get_label() != "<colorbar>"
        ]
        return save(fig, path)

    monkeypatch.setattr(plot_style, "save_png", keep_labels)

    study = tmp_path / "s.toml"
    study.write_text(f"""
[study]
name = "cli"
scenario = "5.2"
runs = ["ASTSMC", {{ name = "CTC_PD", set = {{ "Controller.controller" = "CTC_PD" }} }}]
[experiment]
stop = {STOP}
t_ss = 0.25
[grid]
"Controller.sigma" = [0.02, 0.1]
"Controller.r" = [5.0, 10.0]
[output]
metrics = ["rms_e_ss", "tv_tau"]
[[figures]]
kind = "heatmap"
x = "Controller.r"
y = "Controller.sigma"
metrics = ["rms_e_ss", "tv_tau"]
file = "h.png"
[[figures]]
kind = "histogram"
by = "run"
file = "hist.png"
[[figures]]
kind = "scatter"
x = "tv_tau"
y = "rms_e_ss"
color = "run"
file = "sc.png"
[[tables]]
kind = "wins"
metrics = ["rms_e_ss"]
[[tables]]
kind = "top"
metric = "rms_e_ss"
n = 3
""")
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--serial", "--out", str(out)]) == 0
    rows = read_results(out / "results.csv")
    assert len(rows) == 8 and all(r["status"] == STATUS_OK for r in rows)
    assert {r["run"] for r in rows} == {"ASTSMC", "CTC_PD"}
    figs = out / "figures"
    for name in ("summary.md", "h.png", "hist.png", "sc.png"):
        assert (figs / name).stat().st_size > 0, name
    text = (figs / "summary.md").read_text()
    assert "| ASTSMC | 4 | 0 |" in text and "| CTC_PD | 4 | 0 |" in text
    assert "REDUCED" not in text
    # The parameters' units, from the FMU: in the manifest, the summary and on the heatmap's axes
    # (the enumeration Controller.controller and the metrics' own labels have none to add).
    units = json.loads((out / "study.json").read_text())["units"]
    assert units == {"Controller.sigma": "rad/s", "Controller.r": "1/s"}
    assert "`Controller.r` ∈ {5, 10} 1/s" in text
    assert set(labels["h.png"]) == {("Controller.r [1/s]", "Controller.sigma [rad/s]")}
    # a reduced run says so
    assert main(["sweep", str(study), "--serial", "--stop", "0.2", "--out", str(tmp_path / "o2")]) == 0
    assert "REDUCED STUDY" in (tmp_path / "o2" / "figures" / "summary.md").read_text()


def test_summary_counts_failures(tmp_path, dist):
    data = small_study(tmp_path, grid={"Plant.m1": [0.5, -1.0]})
    del data["montecarlo"]
    study = study_from_dict(data)
    res = run_study(study, tmp_path / "out", serial=True, progress=False)
    path = write_summary(study, read_results(res.results), tmp_path / "fig")
    text = path.read_text()
    assert "| ASTSMC | 1 | 1 |" in text and "## Failed runs" in text and "m1 = -1" in text


def test_summary_tables_on_synthetic_rows():
    from astsmc_harness.studies.sweep.summary import by_table, same_table, sensitivity_table, wins_table

    rows = []
    for d in range(4):
        x = float(d)
        for run, rms in (("A", 1.0 + x), ("B", 2.5 - x), ("C", 1.0 + x)):
            rows.append(
                {
                    "run": run,
                    "grid_index": None,
                    "draw": d,
                    "status": "ok",
                    "p": x,
                    "rms_e_ss[1]": rms,
                    "rms_e_ss[2]": 0.0,
                }
            )
    # A: 1, 2, 3, 4; B: 2.5, 1.5, 0.5, -0.5 -> A best at d = 0, B at d = 1..3
    text = wins_table(rows, ["rms_e_ss[1]"], ["A", "B"])
    assert "| 4 | 1 (25 %) | 3 (75 %) | 0 |" in text
    assert "| 4 | 0 (0 %) | 3 (75 %) | 0 (0 %) | 1 |" in wins_table(
        rows, ["rms_e_ss[1]"], ["A", "B", "C"]
    )  # A = C: a tie
    assert "| 4 | 4 | 0 |" in same_table(rows, "A", "C", ["rms_e_ss[1]"])
    sens = sensitivity_table(rows, ["rms_e_ss[1]"], ["p"], ["A", "B"])
    assert "| A | p | +1.00 |" in sens and "| B | p | -1.00 |" in sens
    assert "| 0 | 3 |" in by_table(rows, "p", ["rms_e_ss[1]"])
