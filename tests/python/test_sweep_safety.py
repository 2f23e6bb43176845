"""Sweeps check first, stop cleanly on Ctrl-C, say when runs failed, and write Parquet too."""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from astsmc_harness.core.paths import FMU_FILES, SCENARIO_DIR
from astsmc_harness.studies.sweep import RESULTS_FILE, StudyError, read_results, run_study, study_from_dict

REPO = Path(__file__).resolve().parents[2]
STOP = 0.5


def study_data(**changes) -> dict:
    data = {
        "study": {"name": "safety", "scenario": "5.2", "runs": ["ASTSMC"]},
        "experiment": {"stop": STOP, "t_ss": 0.25},
        "grid": {"Controller.sigma": [0.02, 0.1], "Controller.r": [5.0, 10.0]},
        "output": {"metrics": ["rms_e_ss", "tv_tau", "gain_condition_ok"]},
    }
    data.update(changes)
    return data


def test_every_figure_and_table_is_checked_before_the_first_run(tmp_path, dist):
    bad = study_data(
        figures=[
            {"kind": "heatmap", "x": "Controller.r", "metrics": ["rms_e_ss"], "file": "h.png"},  # no y
            {"kind": "scatter", "x": "tv_tau", "y": "rms_tau", "color": "run"},  # rms_tau not kept
            {"kind": "histogram", "by": "Controller.sigmaa", "file": "h.png"},  # typo, same file
            {"kind": "pie"},
        ],
        tables=[{"kind": "same", "a": "ASTSMC", "b": "ANSMC"}, {"kind": "top", "n": 0, "metrics": ["rms_e_ss"]}],
    )
    with pytest.raises(StudyError) as info:
        study_from_dict(bad)
    text = str(info.value)
    for expected in (
        "[[figures]] #1 (heatmap): needs y",
        "[[figures]] #2 (scatter): y = 'rms_tau' is not a column of the results",
        "[[figures]] #3 (histogram): by = 'Controller.sigmaa' is not a column",
        "[[figures]] #3 (histogram): file h.png is also written by [[figures]] #1",
        "[[figures]] #4: kind must be one of heatmap, histogram, scatter (got 'pie')",
        "[[tables]] #1 (same): b = 'ANSMC' is not a run of the study (ASTSMC)",
        "[[tables]] #2 (top): n must be a positive integer",
    ):
        assert expected in text, expected

    # from the command line: status 2, one message, no run made
    study = tmp_path / "bad.toml"
    study.write_text(
        '[study]\nscenario = "5.2"\nruns = ["ASTSMC"]\n[experiment]\nstop = 0.5\nt_ss = 0.25\n'
        '[grid]\n"Controller.r" = [5.0, 10.0]\n[[figures]]\nkind = "heatmap"\nx = "Controller.r"\n'
    )
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "astsmc_harness", "sweep", str(study), "--serial", "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert "needs y" in proc.stderr and "Traceback" not in proc.stderr
    assert not (out / RESULTS_FILE).exists()


def test_an_open_loop_fails_before_the_first_run(tmp_path, dist):
    from test_harness_wiring import rename_outputs

    d = tmp_path / "renamed"
    d.mkdir()
    for role, name in FMU_FILES.items():
        if role == "Plant":
            rename_outputs(dist / name, d / name, {"q": "theta"})
        else:
            shutil.copy(dist / name, d / name)
    with pytest.raises(StudyError, match=r"(?s)run ASTSMC: the closed loop is not fully connected.*Controller\.q\[1\]"):
        run_study(study_from_dict(study_data()), tmp_path / "out", serial=True, fmu_dir=d, progress=False)
    assert not (tmp_path / "out" / RESULTS_FILE).exists()


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def test_failed_runs_give_a_non_zero_status_and_parquet_equals_the_csv(tmp_path, dist):
    from astsmc_harness.__main__ import main

    study = tmp_path / "fail.toml"
    study.write_text(
        '[study]\nname = "fail"\nscenario = "5.2"\nruns = ["ASTSMC", "ANSMC"]\n'
        f"[experiment]\nstop = {STOP}\nt_ss = 0.25\n"
        '[grid]\n"Plant.m1" = [0.5, -1.0]\n"Controller.sigma" = [0.02, 0.1]\n'
        '[output]\nmetrics = ["rms_e_ss", "tv_tau", "L_final", "gain_condition_ok"]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--serial", "--out", str(out)]) == 1  # 4 of 8 runs have m1 < 0
    summary = (out / "figures" / "summary.md").read_text()
    assert "- results: 8 of 8 runs recorded, 4 ok, 4 failed" in summary
    # a resumed session with nothing left to run still reports the failures
    assert main(["sweep", str(study), "--serial", "--out", str(out), "--no-figures"]) == 1

    csv_rows = read_results(out / RESULTS_FILE, latest=False)
    table = pq.read_table(out / "results.parquet")
    with open(out / RESULTS_FILE, encoding="utf-8") as f:
        header = f.readline().rstrip("\n").split(",")
    assert table.column_names == header
    pq_rows = table.to_pylist()
    assert len(pq_rows) == len(csv_rows) == 8
    for a, b in zip(csv_rows, pq_rows, strict=True):
        assert a.keys() == b.keys()
        for k in a:
            assert _same(a[k], b[k]), (k, a[k], b[k])
    assert {r["status"] for r in pq_rows} == {"ok", "error"}
    assert any("m1" in (r["error"] or "") for r in pq_rows)
    assert str(table.schema.field("rms_e_ss[1]").type) == "double"
    assert str(table.schema.field("grid_index").type) == "int64"
    assert str(table.schema.field("digest").type) == "string"  # text even when it looks like a number


def test_all_good_is_status_zero(tmp_path, dist):
    from astsmc_harness.__main__ import main

    study = tmp_path / "good.toml"
    study.write_text(f'[study]\nscenario = "5.2"\nruns = ["ASTSMC"]\n[experiment]\nstop = {STOP}\nt_ss = 0.25\n')
    assert main(["sweep", str(study), "--serial", "--out", str(tmp_path / "o"), "--no-figures"]) == 0


SIG_STUDY = f"""
[study]
name = "sig"
scenario = "5.2"
runs = ["ASTSMC"]
[experiment]
stop = {STOP}
t_ss = 0.25
[grid]
"Controller.sigma" = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1]
"Controller.r" = [5.0, 10.0, 15.0, 20.0]
[output]
metrics = ["rms_e_ss", "tv_tau"]
batch_size = 2
"""


@contextlib.contextmanager
def sigint_default_in_children():
    """Children started in the block get SIGINT at its default, as from a terminal, even if this
    run was started with SIGINT ignored: a shell without job control starts its background jobs
    so, the setting is inherited, and a sweep that inherits it cannot be interrupted (that is the
    convention for background jobs, not a fault of the sweep). A handled signal is reset to its
    default in a new program."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize("mode", [["--serial"], ["--workers", "1"]], ids=["serial", "dask"])
def test_ctrl_c_keeps_finished_runs_says_so_and_exits_130(tmp_path, dist, mode):
    study = tmp_path / "sig.toml"
    study.write_text(SIG_STUDY)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "astsmc_harness", "sweep", str(study), "--out", str(out), "--no-figures", *mode]
    env = dict(os.environ, ASTSMC_PROGRESS="0")
    # its own process group, signalled as a whole: what Ctrl-C in a terminal does (workers included)
    with sigint_default_in_children():
        proc = subprocess.Popen(
            cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
        )
    results = out / RESULTS_FILE
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if results.exists() and len(results.read_text().splitlines()) >= 3:  # header + 2 runs
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if "interrupted" in ln]
    assert len(lines) == 1, stderr
    m = re.fullmatch(r"interrupted: (\d+) of 40 runs saved; rerun the same command to resume", lines[0])
    assert m, lines[0]
    saved = int(m.group(1))
    rows = read_results(results)
    assert 2 <= saved < 40 and len(rows) == saved
    assert all(r["status"] == "ok" for r in rows)
    assert len(pq.read_table(out / "results.parquet")) == saved

    again = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"; {saved} already done; 0 failed" in again.stdout
    rows = read_results(results)
    assert len(rows) == 40 and len({r["run_id"] for r in rows}) == 40


def test_a_scenario_connect_table_maps_a_renamed_plant_in_a_sweep(tmp_path, dist):
    from test_harness_wiring import rename_outputs

    d = tmp_path / "renamed"
    d.mkdir()
    for role, name in FMU_FILES.items():
        if role == "Plant":
            rename_outputs(dist / name, d / name, {"q": "theta", "dq": "omega"})
        else:
            shutil.copy(dist / name, d / name)
    scenario = tmp_path / "5.2-renamed.toml"
    scenario.write_text(
        (SCENARIO_DIR / "5.2-robustness.toml").read_text(encoding="utf-8")
        + '\n[connect.Plant]\ntheta = "q"\nomega = "dq"\n',
        encoding="utf-8",
    )
    data = study_data()
    mapped = run_study(
        study_from_dict(dict(data, study=dict(data["study"], scenario=str(scenario)))),
        tmp_path / "mapped",
        serial=True,
        fmu_dir=d,
        progress=False,
    )
    plain = run_study(study_from_dict(data), tmp_path / "plain", serial=True, fmu_dir=dist, progress=False)
    assert mapped.failed_total == plain.failed_total == 0 and mapped.saved == plain.saved == 4
    skip = {"sim_s", "run_s", "worker", "session"}
    a = {r["run_id"]: {k: v for k, v in r.items() if k not in skip} for r in read_results(mapped.results)}
    b = {r["run_id"]: {k: v for k, v in r.items() if k not in skip} for r in read_results(plain.results)}
    assert a == b  # the same metrics, bit for bit, and the same digests
