"""The Gauss–Seidel harness reproduces the pure-Rust closed loop (src/closed_loop.rs) to 1e-12.

The Rust side is the example ``examples/closed_loop_csv.rs`` (``closed_loop::run`` with
``LoopSpec::paper_5_2`` / ``paper_5_4``), which writes the loop's record as CSV with the
harness's column names; its case list is the reference for which runs are compared.
"""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.core.results import SimulationResult

CARGO = shutil.which("cargo")
REPO = Path(__file__).resolve().parents[2]


def _example(*args):
    assert CARGO, "cargo is needed to run the pure-Rust reference loop"
    cmd = [CARGO, "run", "--release", "--quiet", "--example", "closed_loop_csv", "--", *args]
    return subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="module")
def cases():
    return _example("list").split()


CASES = [
    ("5.2", "ASTSMC"),
    ("5.2", "ANFTSMC"),
    ("5.2", "ANSMC"),
    ("5.3", "law40"),
    ("5.3", "law8_noise"),
    ("5.3", "law40_noise"),
    ("5.4", "ASTSMCSC"),
    ("5.4", "ASTSMC"),
    ("5.4", "ASTSMCSC_m0"),
]


def test_every_rust_case_is_compared(cases):
    assert sorted(cases) == sorted(f"{s}:{r}" for s, r in CASES)


@pytest.fixture(scope="module")
def loop(dist):
    with ClosedLoop(dist) as lp:
        yield lp


@pytest.mark.parametrize("case", list(CASES), ids=[f"{s}-{r}" for s, r in CASES])
def test_gauss_seidel_reproduces_the_rust_loop(case, loop, tmp_path):
    sc_id, run = case
    out = tmp_path / "rust.csv"
    _example(f"{sc_id}:{run}", str(out))
    ref = SimulationResult.from_csv(out)
    res = run_scenario(loop, load_scenario(sc_id), run, progress=False)
    assert len(ref["time"]) == len(res["time"])
    assert np.array_equal(ref["time"], res["time"])
    compared = 0
    worst = (0.0, "")
    for name in ref.names:
        if name == "time" or name not in res:
            continue
        a, b = res[name], ref[name]
        err = float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))
        if err > worst[0]:
            worst = (err, name)
        compared += 1
    assert compared >= 20
    assert worst[0] <= 1e-12, f"largest relative difference {worst[0]:.3e} in {worst[1]}"
