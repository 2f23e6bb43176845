"""``astsmc demo``: the 5.2 comparison of ASTSMC, ANFTSMC and ANSMC with the defaults."""

from __future__ import annotations

import sys
from pathlib import Path

from ..core.formatting import text_table
from ..core.paths import OUT_DIR
from ..core.results import prepare_output_folder, write_json
from ..core.scenario import load_scenario
from .outcomes import ScenarioRunner, draw_figures, outcome_json, run_scenario_outcome
from .sections import metrics_rows


def demo(
    out_dir: str | Path | None = None,
    stop: float | None = None,
    fmu_dir: str | Path | None = None,
    stream=None,
    force: bool = False,
) -> int:
    """The 5.2 comparison of ASTSMC, ANFTSMC and ANSMC with the defaults: table + figures.

    ``out_dir`` (default ``out/demo``) must be new or empty; ``force`` empties it first."""
    stream = stream or sys.stdout
    out_dir = prepare_output_folder(Path(out_dir) if out_dir is not None else OUT_DIR / "demo", force=force)
    sc = load_scenario("5.2")
    runner = ScenarioRunner(fmu_dir, stop=stop, total=len(sc.runs))
    try:
        o = run_scenario_outcome(sc, runner, sweeps=False, only_runs=["ASTSMC", "ANFTSMC", "ANSMC"])
        draw_figures(o, out_dir)
    finally:
        runner.close()
    header, rows = metrics_rows(o)
    print(f"Section 5.2: {sc.title} — {runner.experiment(sc).stop:g} s at 1 ms, Gauss–Seidel, fmpy", file=stream)
    print(text_table(header, rows), file=stream)
    print("", file=stream)
    for c in o.claims:
        if c.verdict != "not evaluated":
            print(f"[{c.verdict}] {c.text}", file=stream)
    print("(the comparison over σ and the other sections: astsmc paper)", file=stream)
    print("", file=stream)
    for p in o.figures:
        print(f"figure: {p}", file=stream)
    write_json(out_dir / "metrics.json", outcome_json(o))
    print(f"metrics: {out_dir / 'metrics.json'}", file=stream)
    return 0
