"""The Gauss–Seidel harness reproduces the pure-Rust closed loop (src/closed_loop.rs) to 1e-12.

The Rust side is a throw-away binary compiled by this test against the crate's public API
(``closed_loop::run`` with ``LoopSpec::paper_5_2`` / ``paper_5_4``); it writes the loop's record
as CSV with the harness's column names. Its target folder is ``$ASTSMC_RUST_TARGET`` or
``target/harness-rustloop`` (kept between runs, so only the first build costs time).
"""

import os
import shutil
import subprocess

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.paths import REPO_ROOT
from astsmc_harness.results import SimulationResult

#: (scenario, run) -> Rust expression building the same LoopSpec.
CASES = {
    ("5.2", "ASTSMC"): "LoopSpec::paper_5_2(Law::Astsmc)",
    ("5.2", "ANFTSMC"): "LoopSpec::paper_5_2(Law::Anftsmc)",
    ("5.2", "ANSMC"): "LoopSpec::paper_5_2(Law::Ansmc)",
    ("5.3", "law40"): "{ let mut s = LoopSpec::paper_5_2(Law::Astsmc); s.controller.st.adaptive_law = AdaptiveLaw::Ref29Eq40; s.plant.seed = 1; s }",
    ("5.3", "law8_noise"): "{ let mut s = LoopSpec::paper_5_2(Law::Astsmc); s.plant.noise_q = 1e-3; s.plant.seed = 1; s }",
    ("5.3", "law40_noise"): "{ let mut s = LoopSpec::paper_5_2(Law::Astsmc); s.controller.st.adaptive_law = AdaptiveLaw::Ref29Eq40; s.plant.noise_q = 1e-3; s.plant.seed = 1; s }",
    ("5.4", "ASTSMCSC"): "LoopSpec::paper_5_4(Law::Astsmcsc)",
    ("5.4", "ASTSMC"): "LoopSpec::paper_5_4(Law::Astsmc)",
    ("5.4", "ASTSMCSC_m0"): "{ let mut s = LoopSpec::paper_5_4(Law::Astsmcsc); s.controller.comp.form = ChiForm::M0Scaled; s }",
}

#: Record field -> (harness column base, number of joints or None for a scalar).
FIELDS = [
    ("q", "Plant.q_true", 2), ("dq", "Plant.dq_true", 2), ("q_meas", "Plant.q", 2), ("dq_meas", "Plant.dq", 2),
    ("q_ref", "Trajectory.q_ref", 2), ("dq_ref", "Trajectory.dq_ref", 2), ("ddq_ref", "Trajectory.ddq_ref", 2),
    ("tau", "Controller.tau", 2), ("tau_cmd", "Controller.tau_cmd", 2), ("e", "Controller.e", 2),
    ("s", "Controller.s", 2), ("l", "Controller.L", None), ("delta", "Controller.delta", 2), ("chi", "Controller.chi", 2),
]

MAIN = r"""
use std::io::Write;
use astsmc_fmu::closed_loop::{run, LoopSpec};
#[allow(unused_imports)]
use astsmc_fmu::control::{AdaptiveLaw, ChiForm, Law};

fn spec(case: &str) -> LoopSpec {
    match case {
@@ARMS@@
        _ => panic!("unknown case {case}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let r = run(&spec(&args[1])).expect("closed loop failed");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&args[2]).unwrap());
    writeln!(f, "@@HEADER@@").unwrap();
    for k in 0..r.t.len() {
        let mut row = vec![format!("{:?}", r.t[k])];
@@ROW@@
        writeln!(f, "{}", row.join(",")).unwrap();
    }
}
"""


def _source() -> str:
    arms = "\n".join(f'        "{sc}:{run}" => {expr},' for (sc, run), expr in CASES.items())
    header = ["time"]
    row = []
    for field, col, n in FIELDS:
        if n is None:
            header.append(col)
            row.append(f'        row.push(format!("{{:?}}", r.{field}[k]));')
        else:
            for j in range(n):
                header.append(f"{col}[{j + 1}]")
                row.append(f'        row.push(format!("{{:?}}", r.{field}[k][{j}]));')
    return MAIN.replace("@@ARMS@@", arms).replace("@@HEADER@@", ",".join(header)).replace("@@ROW@@", "\n".join(row))


@pytest.fixture(scope="module")
def rust_loop(tmp_path_factory):
    """Path of the compiled dumper: ``dumper CASE OUT.csv``."""
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail("cargo is needed to build the pure-Rust reference loop", pytrace=False)
    proj = tmp_path_factory.mktemp("rustloop")
    (proj / "src").mkdir()
    (proj / "Cargo.toml").write_text(
        '[package]\nname = "harness_rustloop"\nversion = "0.0.0"\nedition = "2024"\npublish = false\n\n'
        f'[dependencies]\nastsmc_fmu = {{ path = "{REPO_ROOT.as_posix()}" }}\n\n[workspace]\n'
    )
    shutil.copy(REPO_ROOT / "Cargo.lock", proj / "Cargo.lock")  # the crate's pinned versions
    (proj / "src" / "main.rs").write_text(_source())
    target = os.environ.get("ASTSMC_RUST_TARGET", str(REPO_ROOT / "target" / "harness-rustloop"))
    env = dict(os.environ, CARGO_TARGET_DIR=target)
    # --offline first: the crate's own build has already fetched every dependency
    for flags in (["--offline"], []):
        done = subprocess.run([cargo, "build", "--release", "--quiet", *flags], cwd=proj, env=env,
                              capture_output=True, text=True)
        if done.returncode == 0:
            break
    if done.returncode != 0:
        pytest.fail(f"building the reference loop failed:\n{done.stderr[-4000:]}", pytrace=False)
    return os.path.join(target, "release", "harness_rustloop")


@pytest.fixture(scope="module")
def loop(dist):
    with ClosedLoop(dist) as lp:
        yield lp


@pytest.mark.parametrize("case", list(CASES), ids=[f"{s}-{r}" for s, r in CASES])
def test_gauss_seidel_reproduces_the_rust_loop(case, rust_loop, loop, tmp_path):
    sc_id, run = case
    out = tmp_path / "rust.csv"
    subprocess.run([rust_loop, f"{sc_id}:{run}", str(out)], check=True)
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
