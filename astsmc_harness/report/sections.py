"""The pieces of a scenario's section of the report (Markdown), shared by Section 5 and the
robot section: the metrics, surface, sweep and cross-check tables, and the lines around them."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..core.formatting import fmt, markdown_table
from ..core.metrics import LABELS
from ..core.scenario import Scenario

if TYPE_CHECKING:
    from .outcomes import ScenarioOutcome


TABLE_KEYS = ("rms_e", "rms_e_ss", "max_abs_e_ss", "iae", "itae", "tau_sq", "tv_tau", "sat_time", "peak_tau")


def metrics_rows(out: ScenarioOutcome, keys: Iterable[str] = TABLE_KEYS) -> tuple[list[str], list[list[str]]]:
    keys = list(keys)
    header = ["run", "joint"] + [f"{LABELS[k][0]} [{LABELS[k][1]}]" for k in keys] + ["L(T)", "max L"]
    rows = []
    for r in out.runs.values():
        m = r["metrics"]
        for j, jm in enumerate(m["joints"]):
            row = [r["label"], str(j + 1)] + [fmt(jm[k]) for k in keys]
            row += [fmt(m["L_final"]), fmt(m["L_peak"])] if j == 0 else ["", ""]
            rows.append(row)
    return header, rows


#: How a verdict is written in the report.
VERDICT_MARK = {
    "holds": "✅ holds",
    "partly": "⚠️ partly",
    "does not hold": "❌ does not hold",
    "not evaluated": "— not evaluated",
}


def claims_lines(o: ScenarioOutcome) -> list[str]:
    """A scenario's claims: each with its verdict, criterion and evidence, then an empty line."""
    out = []
    for c in o.claims:
        src = "" if c.source == "paper" else f" *(source: {c.source})*"
        out.append(f"- **{c.text}**{src} — {VERDICT_MARK.get(c.verdict, c.verdict)}.")
        if c.criterion:
            out.append(f"  Criterion: {c.criterion}.")
        out += [f"  - {e}" for e in c.evidence]
    return out + [""]


def scenario_head(heading: str, sc: Scenario) -> list[str]:
    """A scenario's section heading and its description, each followed by an empty line."""
    return [heading, ""] + ([sc.description, ""] if sc.description else [])


def figure_lines(o: ScenarioOutcome, out_dir: Path) -> list[str]:
    """The scenario's figures as Markdown images, each followed by an empty line."""
    return [line for p in o.figures for line in (f"![{p.stem}]({_rel(p, out_dir)})", "")]


def runs_lines(o: ScenarioOutcome, plant_wall: Callable[[Mapping[str, Any]], float] | None = None) -> list[str]:
    """The Markdown of a closed-loop scenario's runs, each paragraph followed by an empty line:
    the experiment and the wall time of each run (with, when ``plant_wall`` gives it, the part
    of it in the plant FMU's doStep), the metrics table and the gain condition."""
    out = []
    first = next(iter(o.runs.values()))["result"]
    meta = first.meta if first is not None else {}
    if meta:
        if plant_wall is None:
            walls = "Wall time per run: " + ", ".join(f"{r['label']} {r['wall_time_s']:.2f} s" for r in o.runs.values())
        else:
            walls = "Wall time per run (of it, the plant FMU's doStep): " + ", ".join(
                f"{r['label']} {r['wall_time_s']:.2f} s ({plant_wall(r):.2f} s)" for r in o.runs.values()
            )
        experiment = f"{meta.get('stop'):g} s at h = {meta.get('step'):g} s, master {meta.get('master')}"
        out += [f"Runs: {experiment}. {walls}.", ""]
    out += [markdown_table(*metrics_rows(o)), ""]
    gc = gain_condition_line(o)
    if gc:
        out += [gc, ""]
    return out


def gain_condition_line(out: ScenarioOutcome) -> str | None:
    """What the controller FMU reported of condition (11) in each run, as a sentence."""
    gc = {
        r["label"]: r["final_outputs"].get("gain_condition_ok")
        for r in out.runs.values()
        if "gain_condition_ok" in r["final_outputs"]
    }
    if not gc:
        return None
    return (
        "Gain condition (11) `9k1²k2² + 8k2²k3 < 4k3k4` as reported by the controller FMU "
        "(`gain_condition_ok`): " + ", ".join(f"{k}: {v}" for k, v in gc.items()) + "."
    )


def surface_rows(out: ScenarioOutcome) -> tuple[list[str], list[list[str]]]:
    if out.surface is None:
        raise ValueError(f"scenario {out.scenario.id}: no surface result")
    header = [
        "surface",
        "t(|e|≤1e-2) [s]",
        "t(|e|≤1e-3) [s]",
        "t(|e|≤1e-6) [s]",
        "max|e−e_FT|",
        "max|ė−ė_FT|",
        "max|℘̇|",
    ]
    rows = []
    for c in out.surface.curves:
        m = c.metrics
        name = "fast terminal" if c.theta is None else f"proposed θ = {c.theta:g}"
        rows.append(
            [
                name,
                fmt(m["t_reach_0.01"]),
                fmt(m["t_reach_0.001"]),
                fmt(m["t_reach_1e-06"]),
                fmt(m["max_diff_e_vs_ft"]),
                fmt(m["max_diff_edot_vs_ft"]),
                "unbounded" if c.theta is None else fmt(m["max_abs_wp_dot"]),
            ]
        )
    return header, rows


def sweep_rows(sw: Mapping) -> tuple[list[str], list[list[str]]]:
    any_run = next(iter(sw["runs"].values()))
    metrics = [k for k in ("rms_e_ss", "max_abs_e_ss", "tv_tau") if k in any_run[0]["joints"][0]]
    header = (
        ["run", sw["parameter"]]
        + [f"{LABELS[k][0]} j{j + 1}" for k in metrics for j in range(len(any_run[0]["joints"]))]
        + ["max L"]
    )
    rows = []
    for name, series in sw["runs"].items():
        for v, m in zip(sw["values"], series, strict=True):
            rows.append(
                [name, fmt(float(v))] + [fmt(jm[k]) for k in metrics for jm in m["joints"]] + [fmt(m["L_peak"])]
            )
    for name, m in sw["baseline"].items():
        rows.append([name, "(not used)"] + [fmt(jm[k]) for k in metrics for jm in m["joints"]] + [fmt(m["L_peak"])])
    return header, rows


def _rel(path: Path, base: Path) -> str:
    try:
        return str(path.relative_to(base))
    except ValueError:
        return str(path)


def crosscheck_markdown(checks: list[dict]) -> list[str]:
    lines = ["## Co-simulation masters, and the SSP archives in fmpy and libcosim", ""]
    lines.append("Each robot scenario's SSP archive (`dist/<scenario>.ssp`, run named in `[ssp]`) runs in")
    lines.append(
        "`fmpy.ssp.simulate_ssp` and in libcosim (`libcosimpy` `CosimExecution.from_ssp_file`). Both are Jacobi"
    )
    lines.append(
        "masters: they are compared with the harness's Jacobi master set up as each tool is (fmpy: connections at 0"
    )
    lines.append(
        "for the first step, `t += h`; libcosim: consistent initial values, integer-ns clock). Differences are"
    )
    lines.append("max |a − b| over every output of every FMU at every communication point. The first columns show how")
    lines.append("much the master itself matters: Gauss–Seidel (the report's runs) against Jacobi (one step of delay).")
    lines.append("")
    lines += crosscheck_table(checks)
    lines.append("")
    lines.append(
        'The two clocks (`t += h` and libcosim\'s nanoseconds) differ by rounding only; the "ns vs t+=h" column'
    )
    lines.append(
        "shows how far that moves q. The controller samples on its own grid and treats a sample instant within"
    )
    lines.append(
        "1e-6 of a period of a communication point as that point, so clock rounding does not move its samples."
    )
    lines.append("The Gauss–Seidel master reproduces the pure-Rust loop of `src/closed_loop.rs` (test")
    lines.append("`tests/python/test_harness_rust_loop.py`, tolerance 1e-12).")
    lines.append("")
    return lines


def crosscheck_table(checks: Sequence[dict]) -> list[str]:
    """The cross-check table's lines (Markdown), one row per archive."""
    header = [
        "section",
        "run",
        "max|Δq| GS vs Jacobi [rad]",
        "RMS e (t≥t_ss) GS",
        "RMS e (t≥t_ss) Jacobi",
        "fmpy vs harness",
        "libcosim vs harness",
        "max|Δq| ns vs t+=h clock",
        "fmpy wall [s]",
        "libcosim wall [s]",
    ]
    rows = []
    for c in checks:
        lib = fmt(c.get("libcosim_vs_jacobi_ns"))
        if c.get("libcosim_ignored"):
            lib += (
                " ⚠️ libcosim ignores "
                + ", ".join(x.split(" ")[0] for x in c["libcosim_ignored"])
                + " (FMI Enumeration): another scenario"
            )
        row = [
            c["scenario"],
            c["run"],
            fmt(c["gs_vs_jacobi_q"]),
            "/".join(fmt(x) for x in c["gs_rms_e_ss"]),
            "/".join(fmt(x) for x in c["jacobi_rms_e_ss"]),
            fmt(c.get("fmpy_vs_jacobi_zero")),
            lib,
            fmt(c.get("ns_vs_accumulate_grid_q")),
            fmt(c.get("fmpy_wall_s")),
            fmt(c.get("libcosim_wall_s")),
        ]
        rows.append(row)
    return markdown_table(header, rows).split("\n")
