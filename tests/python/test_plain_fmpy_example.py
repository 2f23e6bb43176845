"""``examples/plain_fmpy.py`` (the README's plain-fmpy example) runs, writes its plot, and its
loop is the harness's: q[1] and q_ref[1] equal the harness's 5.2 ANFTSMC run (same FMU
defaults, Gauss–Seidel, 1 ms) to 1e-12."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np

from astsmc_harness import ClosedLoop, load_scenario, run_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plain_fmpy.py"


def test_plain_fmpy_example_couples_the_three_fmus_like_the_harness(dist, tmp_path):
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "--dist", str(dist), "--stop", "2", "--out", str(tmp_path)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    png = (tmp_path / "plain_fmpy.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    with open(tmp_path / "plain_fmpy.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2001
    t = np.array([float(r["time"]) for r in rows])
    q1 = np.array([float(r["q[1]"]) for r in rows])
    qref1 = np.array([float(r["q_ref[1]"]) for r in rows])

    sc = load_scenario("5.2")
    with ClosedLoop(dist) as loop:
        res = run_scenario(loop, sc, "ANFTSMC", experiment=sc.experiment.replace(stop=2.0), progress=False)
    assert np.array_equal(t, res["time"])
    assert np.max(np.abs(qref1 - res["Trajectory.q_ref[1]"])) < 1e-12
    assert np.max(np.abs(q1 - res["Plant.q[1]"])) < 1e-12
    assert abs(q1[-1] - qref1[-1]) < 1e-3  # and it tracks


def test_readme_lists_every_enumeration_with_the_values_of_the_model_descriptions():
    import re

    from fmpy import read_model_description

    repo = EXAMPLE.parents[1]
    table = {}
    for line in (repo / "README.md").read_text(encoding="utf-8").splitlines():
        m = re.match(r"\| `(\w+)` \| `(\w+)` \| (.+?) \| (\d+) \|$", line)
        if m:
            items = dict((int(v), n) for v, n in re.findall(r"(\d+) = (\w+)", m[3]))
            table[(m[1], m[2])] = (items, int(m[4]))
    declared = {}
    for xml in sorted((repo / "modelDescription").glob("*.xml")):
        md = read_model_description(str(xml), validate=False)
        for v in md.modelVariables:
            if v.type == "Enumeration":
                items = {int(i.value): i.name for i in v.declaredType.items}
                declared[(md.modelName, v.name)] = (items, int(v.start))
    assert declared and table == declared
