"""Every scenario runs, its figures are written and every claim gets a computed verdict;
the command line writes CSV + metrics JSON; the demo prints the table.

The runs use the scenarios' own stop times unless ``ASTSMC_TEST_STOP`` shortens them.
"""

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from astsmc_harness.core.results import SimulationResult
from astsmc_harness.core.scenario import list_scenarios
from astsmc_harness.report.demo import demo
from astsmc_harness.report.paper import paper

VERDICTS = {"holds", "partly", "does not hold"}


@pytest.fixture(scope="module")
def report(dist, tmp_path_factory, test_stop):
    out = tmp_path_factory.mktemp("report")
    path = paper(out, stop=test_stop, fmu_dir=dist, progress=False, tools=False)  # tools: test_ssp_tools.py
    return out, path


def test_every_scenario_is_in_the_report_with_its_figures(report):
    out, path = report
    text = path.read_text(encoding="utf-8")
    data = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    by_id = {s["id"]: s for s in data["scenarios"]}
    by_id |= {s["id"]: s for s in data["beyond"]["scenarios"]}  # the N-joint arms, in their own section
    for sc in list_scenarios():
        assert (f"## {sc.id} " if sc.robot is None else f": `{sc.id}`") in text
        assert sc.id in by_id
        for f in sc.figures:
            png = out / "figures" / f["file"]
            assert png.is_file() and png.stat().st_size > 10_000, png
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert f"figures/{f['file']}" in text
        if sc.kind == "closed_loop":
            runs = by_id[sc.id]["runs"]
            assert set(runs) == {r.name for r in sc.runs}
            for r in runs.values():
                for j in r["metrics"]["joints"]:
                    assert all(v is None or np.isfinite(v) for v in j.values())


def test_every_claim_has_a_computed_verdict_with_numbers(report):
    out, path = report
    data = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    n = 0
    for s in data["scenarios"] + data["beyond"]["scenarios"]:  # Section 5, then the N-joint arms
        for c in s.get("claims", []):
            assert c["verdict"] in VERDICTS, c
            assert c["evidence"] and any(ch.isdigit() for ch in " ".join(c["evidence"]))
            n += 1
    assert n == sum(len(sc.claims) for sc in list_scenarios())
    # the arms' claims (the saturation scenarios) open "Beyond the paper": a matrix of the verdicts
    # (one row per claim, one column per arm), then one row per claim and arm with its numbers
    beyond = path.read_text(encoding="utf-8").split("## Beyond the paper")[1]
    section = beyond.split("### The paper's saturation question on the real arms")[1].split("### Summary")[0]
    matrix, details = section.split("The numbers behind each verdict")
    arm_claims = [c["id"] for s in data["beyond"]["scenarios"] for c in s.get("claims", [])]
    generic = {i.split("-", 1)[1] for i in arm_claims}
    rows = [line for line in matrix.splitlines() if line.startswith("| ") and not line.startswith("| claim |")]
    assert arm_claims and len(rows) == len(generic)
    rows = [line for line in details.splitlines() if line.startswith("| ") and not line.startswith("| arm |")]
    assert len(rows) == len(arm_claims) and all(f"| {i} |" in "".join(rows) for i in arm_claims)
    assert all(any(v in row for v in ("holds", "partly", "does not hold", "not evaluated")) for row in rows)


def run_5_2(repo_root, dist, out, stop: str, *overrides: str) -> subprocess.CompletedProcess:
    """``python -m astsmc_harness run 5.2 --run ASTSMC`` with ``--set`` of each override."""
    cmd = [sys.executable, "-m", "astsmc_harness", "run", "5.2", "--run", "ASTSMC"]
    for o in overrides:
        cmd += ["--set", o]
    cmd += ["--stop", stop, "--out", str(out), "--fmu-dir", str(dist)]
    return subprocess.run(cmd, cwd=repo_root, capture_output=True, text=True, env=dict(os.environ, ASTSMC_PROGRESS="0"))


def test_cli_run_writes_csv_and_metrics(dist, tmp_path, repo_root):
    out = tmp_path / "run"
    done = run_5_2(repo_root, dist, out, "0.5", "Controller.sigma=0.02", "Plant.q0=0.6,-0.1")
    assert done.returncode == 0, done.stderr
    res = SimulationResult.from_csv(out / "ASTSMC.csv")
    assert len(res["time"]) == 501 and res["Plant.q_true[1]"][0] == pytest.approx(0.6)
    m = json.loads((out / "metrics.json").read_text())
    run = m["runs"]["ASTSMC"]
    assert run["parameters"]["Controller"]["sigma"] == 0.02
    assert m["overrides"] == {"Controller.sigma": 0.02, "Plant.q0": [0.6, -0.1]}
    assert "RMS e" in done.stdout


def test_cli_reports_bad_overrides(dist, tmp_path, repo_root):
    done = run_5_2(repo_root, dist, tmp_path, "0.1", "Controller.sigmaa=1")
    assert done.returncode == 2 and "sigma" in done.stderr


def test_demo_prints_the_table_and_figure_paths(dist, tmp_path):
    buf = io.StringIO()
    assert demo(tmp_path, stop=1.0, fmu_dir=dist, stream=buf) == 0
    text = buf.getvalue()
    for name in ("ASTSMC", "ANFTSMC", "ANSMC", "RMS e", "figure:"):
        assert name in text
    assert (tmp_path / "fig3_tracking.png").is_file()
