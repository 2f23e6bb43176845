"""Running scenarios and writing the report of ``python -m astsmc_harness paper``.

Everything in the report is computed by this module from the runs: the metrics tables, the
claims' verdicts and the figures. Nothing is typed in by hand, so regenerating the report
regenerates its numbers.
"""

from __future__ import annotations

import math
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import figures
from .claims import ClaimResult, Context, evaluate_all
from .core.closed_loop import ClosedLoop
from .core.errors import OutputFolderError
from .core.formatting import fmt, markdown_table, text_table
from .core.metrics import LABELS
from .core.paths import OUT_DIR
from .core.results import SimulationResult, prepare_output_folder, write_json
from .core.scenario import Scenario, list_scenarios, load_scenario, parse_connect
from .core.values import number
from .surface import SurfaceResult, simulate_surfaces

TABLE_KEYS = ("rms_e", "rms_e_ss", "max_abs_e_ss", "iae", "itae", "tau_sq", "tv_tau", "sat_time", "peak_tau")


class Runner:
    """One :class:`ClosedLoop` shared by every run (reset between runs), with a run counter."""

    def __init__(
        self,
        fmu_dir: str | Path | None = None,
        stop: float | None = None,
        progress: bool | None = None,
        total: int | None = None,
        master: str | None = None,
        connect: Mapping[str, Any] | None = None,
    ):
        self.fmu_dir = fmu_dir
        self.connect = parse_connect(connect or {})  # on top of each scenario's [connect]
        self.stop = stop
        self.progress = progress
        self.total = total
        self.master = master
        self.count = 0
        self._loop: ClosedLoop | None = None

    @property
    def loop(self) -> ClosedLoop:
        if self._loop is None:
            self._loop = ClosedLoop(self.fmu_dir, connect=self.connect)
        return self._loop

    def _loop_for(self, sc: Scenario) -> ClosedLoop:
        """The loop of the scenario's robot (``dist/<robot>/``, or the 2-link set), with the
        scenario's ``[connect]`` renames (and the runner's on top)."""
        renames = {r: dict(m) for r, m in sc.connect.items()}
        for r, m in self.connect.items():
            renames.setdefault(r, {}).update(m)
        renames = {r: m for r, m in renames.items() if m}
        if self._loop is not None and (self._loop.renames != renames or self._loop.robot != sc.robot):
            self.close()
        if self._loop is None:
            self._loop = ClosedLoop(self.fmu_dir, connect=renames, robot=sc.robot)
        return self._loop

    def close(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None

    def experiment(self, sc: Scenario):
        exp = sc.experiment
        if self.stop is not None:
            exp = exp.replace(stop=min(self.stop, exp.stop), t_ss=min(exp.t_ss, 0.5 * min(self.stop, exp.stop)))
        return exp

    def run(
        self, sc: Scenario, run: str, overrides: Mapping[str, Any] | None = None, tag: str = ""
    ) -> SimulationResult:
        self.count += 1
        spec = sc.run(run)
        counter = f"[{self.count}/{self.total}] " if self.total else ""
        label = f"{counter}{sc.id} {spec.name}{(' ' + tag) if tag else ''}"
        params = sc.run_parameters(spec, overrides)
        res = self._loop_for(sc).run(
            self.experiment(sc),
            params,
            master=self.master,
            progress=self.progress,
            label=label,
            time_components=sc.robot is not None,  # the plant's share of an N-joint run
        )
        res.meta.update(scenario=sc.id, run=spec.name, label=spec.label)
        return res


@dataclass
class Outcome:
    scenario: Scenario
    runs: dict[str, dict] = field(default_factory=dict)
    sweeps: dict[str, dict] = field(default_factory=dict)
    surface: SurfaceResult | None = None
    claims: list[ClaimResult] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    #: run -> the earlier run it repeats bit for bit (:func:`~astsmc_harness.figures.identical_runs`)
    identical: dict[str, str] = field(default_factory=dict)

    def context(self) -> Context:
        return Context(self.runs, self.sweeps, self.surface)


def count_runs(scenarios: Iterable[Scenario], sweeps: bool = True) -> int:
    n = 0
    for sc in scenarios:
        if sc.kind != "closed_loop":
            continue
        n += len(sc.runs)
        if sweeps:
            n += sum(len(s.values) * len(s.runs) for s in sc.sweeps)
    return n


def surface_params(sc: Scenario) -> dict:
    s = dict(sc.surface)
    out: dict[str, Any] = {
        k: number(s[k], f"5.1 {k}")
        for k in ("e0", "alpha", "hbar1", "hbar2", "c1", "c2", "b1", "b2", "stop", "dt")
        if k in s
    }
    if "thetas" in s:
        out["thetas"] = tuple(number(x, "5.1 theta") for x in s["thetas"])
    return out


def run_scenario_outcome(
    sc: Scenario,
    runner: Runner | None,
    sweeps: bool = True,
    keep_signals: bool = True,
    only_runs: Iterable[str] | None = None,
) -> Outcome:
    out = Outcome(sc)
    if sc.kind == "surface":
        out.surface = simulate_surfaces(**surface_params(sc))
    else:
        if runner is None:
            raise ValueError(f"scenario {sc.id}: a closed-loop scenario needs a Runner")
        wanted = [r.name for r in sc.runs] if only_runs is None else [sc.run(r).name for r in only_runs]
        for name in wanted:
            res = runner.run(sc, name)
            out.runs[name] = {
                "metrics": res.metrics(),
                "result": res if keep_signals else None,
                "label": sc.run(name).label,
                "wall_time_s": res.meta["wall_time_s"],
                "final_outputs": res.meta.get("final_outputs", {}),
            }
            if "step_wall_s" in res.meta:
                out.runs[name]["step_wall_s"] = res.meta["step_wall_s"]
        if sweeps:
            for sw in sc.sweeps:
                entry: dict[str, Any] = {
                    "parameter": sw.parameter,
                    "label": sw.label,
                    "values": list(sw.values),
                    "runs": {},
                    "baseline": {},
                    "wall_time_s": 0.0,
                }
                for name in sw.runs:
                    series = []
                    for v in sw.values:
                        res = runner.run(sc, name, {sw.parameter: v}, tag=f"{sw.parameter}={v:g}")
                        series.append(res.metrics())
                        entry["wall_time_s"] += res.meta["wall_time_s"]
                    entry["runs"][name] = series
                for name in sw.baseline:
                    entry["baseline"][name] = (
                        out.runs[name]["metrics"] if name in out.runs else runner.run(sc, name).metrics()
                    )
                out.sweeps[sw.name] = entry
    out.claims = evaluate_all(sc.claims, out.context())
    return out


def draw_figures(out: Outcome, fig_dir: Path, specs: Iterable[Mapping] | None = None, note: str = "") -> list[Path]:
    """Draw ``specs`` (default: the scenario's ``[[figures]]``); ``note`` is added to every title."""
    sc = out.scenario
    paths = []
    labels = {n: r["label"] for n, r in out.runs.items()}
    for f in sc.figures if specs is None else specs:
        kind, file = f["kind"], fig_dir / f["file"]
        title = f.get("title", f"{sc.id}: {sc.title}") + (f"\n{note}" if note else "")
        if kind == "surface" and out.surface is not None:
            paths.append(figures.surface_figure(out.surface, file, title=title))
            continue
        runs = {
            n: out.runs[n]["result"] for n in f.get("runs", []) if n in out.runs and out.runs[n]["result"] is not None
        }
        sigma = None
        if runs:
            first = next(iter(runs.values()))
            sigma = first.meta.get("parameters", {}).get("Controller", {}).get("sigma")
        if kind in ("tracking", "joints") and runs:
            limits = None
            if f.get("limits"):
                p = next(iter(runs.values())).meta["parameters"]["Controller"]
                nj = next(iter(runs.values())).meta["n_joints"]
                limits = [
                    (p.get(f"tau_min[{j}]", -math.inf), p.get(f"tau_max[{j}]", math.inf)) for j in range(1, nj + 1)
                ]
            draw = figures.tracking_figure if kind == "tracking" else figures.joints_figure
            paths.append(draw(runs, labels, file, title=title, limits=limits))
        elif kind == "adaptation" and runs:
            paths.append(figures.adaptation_figure(runs, labels, file, sigma=sigma, title=title))
        elif kind == "noise" and runs:
            paths.append(figures.noise_figure(runs, labels, file, sigma=sigma, title=title))
        elif kind == "sweep" and f["sweep"] in out.sweeps:
            sw = out.sweeps[f["sweep"]]
            metrics = next(s.metrics for s in sc.sweeps if s.name == f["sweep"])
            paths.append(
                figures.sweep_figure(
                    sw, labels, file, metrics, title=title if "title" in f else f"{sc.id}: sweep of {sw['parameter']}"
                )
            )
    out.figures = paths
    return paths


_RUN_FIGURES = ("tracking", "joints", "adaptation", "noise")


def plot_runs(
    sc: Scenario, results: Mapping[str, SimulationResult], out_dir: Path, overrides: Mapping[str, Any] | None = None
) -> list[Path]:
    """The figures of ``run --plot``: the scenario's figures of runs (tracking, adaptation,
    noise) drawn with the runs that were run, or, for a scenario without any, the tracking
    figure of every run (the per-joint small multiples beyond two joints; plus L and ‖s‖
    when the controller adapts L)."""
    out = Outcome(
        sc, runs={n: {"result": r, "label": sc.run(n).label, "metrics": r.metrics()} for n, r in results.items()}
    )
    specs = [f for f in sc.figures if f.get("kind") in _RUN_FIGURES and set(f.get("runs", [])) & set(results)]
    if not specs and results:
        many = any((r.meta.get("n_joints") or 0) > 2 for r in results.values())
        specs = [{"kind": "joints" if many else "tracking", "file": "tracking.png", "runs": list(results)}]
        if any(r.meta.get("controller_law") in ("ASTSMC", "ASTSMCSC") for r in results.values()):
            specs.append({"kind": "adaptation", "file": "adaptation.png", "runs": list(results)})
    note = ", ".join(f"{k} = {v}" for k, v in (overrides or {}).items())
    return draw_figures(out, Path(out_dir), specs, note=f"overrides: {note}" if note else "")


# ----- text output --------------------------------------------------------------------------


def metrics_rows(out: Outcome, keys: Iterable[str] = TABLE_KEYS) -> tuple[list[str], list[list[str]]]:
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


def scenario_head(heading: str, sc: Scenario) -> list[str]:
    """A scenario's section heading and its description, each followed by an empty line."""
    return [heading, ""] + ([sc.description, ""] if sc.description else [])


def figure_lines(o: Outcome, out_dir: Path) -> list[str]:
    """The scenario's figures as Markdown images, each followed by an empty line."""
    return [line for p in o.figures for line in (f"![{p.stem}]({_rel(p, out_dir)})", "")]


def runs_lines(o: Outcome, plant_wall: Callable[[Mapping[str, Any]], float] | None = None) -> list[str]:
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


def gain_condition_line(out: Outcome) -> str | None:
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


def surface_rows(out: Outcome) -> tuple[list[str], list[list[str]]]:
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


_VERDICT_MARK = {
    "holds": "✅ holds",
    "partly": "⚠️ partly",
    "does not hold": "❌ does not hold",
    "not evaluated": "— not evaluated",
}


def _git(cwd: Path, *args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None


def source_state(out_dir: str | Path) -> dict:
    """The git state the report comes from: the repository that holds the output folder, else
    the one of the current directory (where the FMUs were built).

    ``commit`` (full hash, or ``None`` outside a repository), ``dirty`` (tracked files with
    uncommitted changes, relative to the repository; the output folder itself not counted),
    ``tracked_output`` (the output
    folder is inside that repository and not ignored: a committed report such as docs/report).
    """
    out = Path(out_dir).resolve()
    probe = out
    while not probe.is_dir():  # the folder may not exist yet
        probe = probe.parent
    state: dict = {"commit": None, "dirty": [], "tracked_output": False}
    for base in (probe, Path.cwd()):
        top = _git(base, "rev-parse", "--show-toplevel")
        if top is not None and top.returncode == 0:
            break
    else:
        return state
    root = Path(top.stdout.strip()).resolve()
    head = _git(root, "rev-parse", "HEAD")
    state["commit"] = head.stdout.strip() if head is not None and head.returncode == 0 else None
    spec = ["."]
    if out.is_relative_to(root):
        rel = out.relative_to(root).as_posix()
        if rel != ".":
            spec.append(f":(exclude){rel}")
        ignored = _git(root, "check-ignore", "-q", "--no-index", rel)
        state["tracked_output"] = ignored is not None and ignored.returncode == 1
    status = _git(root, "status", "--porcelain", "--untracked-files=no", "--", *spec)
    if status is not None and status.returncode == 0:
        state["dirty"] = [line[3:] for line in status.stdout.splitlines() if line.strip()]
    return state


def commit_line(state: Mapping) -> str:
    """The report's record of where it came from; loud when the tree had uncommitted changes."""
    if not state.get("commit"):
        return "- commit: **unknown** (not generated inside a git repository)"
    line = f"- commit: `{state['commit']}`"
    if state.get("dirty"):
        files = ", ".join(f"`{f}`" for f in state["dirty"][:8]) + (", ..." if len(state["dirty"]) > 8 else "")
        line = (
            f"- **⚠️ NOT REPRODUCIBLE FROM A COMMIT: generated from `{state['commit']}` with uncommitted changes to "
            f"{len(state['dirty'])} tracked file(s)** ({files})"
        )
    return line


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


def write_markdown(
    outcomes: list[Outcome],
    out_dir: Path,
    runner: Runner | None,
    wall: float,
    checks: list[dict] | None = None,
    state: Mapping | None = None,
    beyond: Mapping[str, Any] | None = None,
) -> Path:
    """The report's README.md: Section 5's scenarios (``outcomes``), the cross-check of their
    archives, and, when ``beyond`` holds outcomes of robot scenarios, the section "Beyond the
    paper" (:mod:`astsmc_harness.beyond`; keys ``outcomes``, ``wall``, ``runs``, ``checks``,
    ``amplitudes``). The header's run count and wall time are Section 5's."""
    lines: list[str] = []
    add = lines.append
    add("# Section 5 of the ASTSMC paper, reproduced with the FMUs")
    add("")
    add("Generated by `astsmc paper` — every number, verdict and figure below is computed")
    add("by that command from co-simulation runs of `dist/JointTrajectory.fmu`, `dist/SlidingModeController.fmu`")
    add("and `dist/TwoLinkArm.fmu` in fmpy (Gauss–Seidel master, 1 ms communication step). Do not edit by hand.")
    add("")
    stop_note = (
        f" **Shortened run: stop time {runner.stop:g} s** (not the scenarios' own)." if runner and runner.stop else ""
    )
    add(commit_line(state if state is not None else source_state(out_dir)))
    n_runs = (beyond or {}).get("paper_runs", runner.count if runner else 0)
    add(
        f"- Python {platform.python_version()}; {n_runs} closed-loop runs "
        f"(scenarios and sweeps) in {wall:.1f} s wall time, 5.1 included.{stop_note}"
    )
    add(
        "- scenario files: `astsmc_harness/scenarios/*.toml`; "
        "metrics and verdicts as JSON: [`metrics.json`](metrics.json)."
    )
    add(
        "- tracking error `e = q_true − q_ref` (noise-free position); "
        "integrals of `e` by the trapezoidal rule, of `τ` exactly under the"
    )
    add(
        '  zero-order hold; "t≥t_ss" is the steady-state window (t_ss = 10 s); '
        "`TV(τ)` = Σ|τ_{k+1} − τ_k| (chattering index);"
    )
    add("  `t_sat` = time with the command outside the torque limits; `L` only for the super-twisting controllers.")
    add("")
    add("## The paper's claims against our numbers")
    add("")
    add("| section | claim | verdict |")
    add("|---|---|---|")
    for o in outcomes:
        for c in o.claims:
            src = "" if c.source == "paper" else f" *({c.source})*"
            add(f"| {o.scenario.id} | {c.text}{src} | {_VERDICT_MARK.get(c.verdict, c.verdict)} |")
    add("")
    for o in outcomes:
        sc = o.scenario
        lines += scenario_head(f"## {sc.id} {sc.title} ({sc.figure})", sc)
        lines += figure_lines(o, out_dir)
        if o.surface is not None:
            add(markdown_table(*surface_rows(o)))
            add("")
        if o.runs:
            lines += runs_lines(o)
        for sw in o.sweeps.values():
            add(f"### Sweep of {sw['parameter']} ({sw.get('label', '')})")
            add("")
            add(markdown_table(*sweep_rows(sw)))
            add("")
        if o.claims:
            add("### Claims")
            add("")
            for c in o.claims:
                src = "" if c.source == "paper" else f" *(source: {c.source})*"
                add(f"- **{c.text}**{src} — {_VERDICT_MARK.get(c.verdict, c.verdict)}.")
                if c.criterion:
                    add(f"  Criterion: {c.criterion}.")
                for e in c.evidence:
                    add(f"  - {e}")
            add("")
    if checks:
        lines += crosscheck_markdown(checks)
    if beyond and beyond.get("outcomes"):
        from .beyond import markdown as beyond_markdown

        lines += beyond_markdown(
            beyond["outcomes"],
            out_dir,
            beyond["wall"],
            beyond["runs"],
            beyond.get("checks"),
            beyond.get("amplitudes"),
            stop=runner.stop if runner else None,
        )
    path = out_dir / "README.md"
    path.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return path


def outcome_json(o: Outcome) -> dict:
    d: dict[str, Any] = {"id": o.scenario.id, "title": o.scenario.title, "claims": [c.as_dict() for c in o.claims]}
    if o.surface is not None:
        d["surface"] = {"params": o.surface.params, "curves": {c.label: c.metrics for c in o.surface.curves}}
    if o.runs:
        d["runs"] = {
            n: {
                "label": r["label"],
                "metrics": r["metrics"],
                "wall_time_s": r["wall_time_s"],
                "final_outputs": r["final_outputs"],
                "parameters": r["result"].meta.get("parameters") if r["result"] is not None else None,
            }
            for n, r in o.runs.items()
        }
        for n, r in o.runs.items():
            if "step_wall_s" in r:
                d["runs"][n]["step_wall_s"] = r["step_wall_s"]
        if o.identical:
            d["identical_runs"] = dict(o.identical)
    if o.sweeps:
        d["sweeps"] = o.sweeps
    return d


def paper(
    out_dir: str | Path = OUT_DIR / "report",
    stop: float | None = None,
    scenarios: Iterable[str] | None = None,
    sweeps: bool = True,
    fmu_dir: str | Path | None = None,
    progress: bool | None = None,
    tools: bool = True,
    force: bool = False,
    allow_dirty: bool = False,
) -> Path:
    """Run every scenario (or the given ones), write ``README.md``, ``metrics.json`` and figures.

    ``out_dir`` must be new or empty (``force`` empties it first). The report records the git
    commit it comes from; into a folder tracked by git (the committed ``docs/report``) it is
    written only from a clean tree, unless ``allow_dirty`` (the report then says so loudly).

    Scenarios that name a ``robot`` (the N-joint arms, ``beyond-*.toml``) go into the section
    "Beyond the paper" at the end (:mod:`astsmc_harness.beyond`), with their own run count and
    wall time; Section 5's part of the report is the same with or without them.

    ``tools``: also run each robot scenario's SSP archive in fmpy and libcosim and report how
    they agree with the harness's masters (:mod:`astsmc_harness.core.crosscheck`)."""
    out_dir = Path(out_dir)
    scs = [load_scenario(s) for s in scenarios] if scenarios else list_scenarios()
    arms = [sc for sc in scs if sc.robot is not None]
    scs = [sc for sc in scs if sc.robot is None]
    state = source_state(out_dir)
    if state["tracked_output"] and state["dirty"] and not allow_dirty:
        raise OutputFolderError(
            f"{out_dir} is tracked by git and the tree has uncommitted changes ({', '.join(state['dirty'][:5])}"
            f"{', ...' if len(state['dirty']) > 5 else ''}): the committed report must come from a commit. "
            "Commit first, or give --allow-dirty (the report is then marked as not reproducible)"
        )
    prepare_output_folder(out_dir, force=force)
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    runner = Runner(fmu_dir, stop=stop, progress=progress, total=count_runs(scs + arms, sweeps))
    t0 = time.perf_counter()
    outcomes = []
    checks = []
    beyond: dict[str, Any] = {"outcomes": [], "checks": [], "amplitudes": {}}
    try:
        for sc in scs:
            o = run_scenario_outcome(sc, runner, sweeps=sweeps)
            draw_figures(o, fig_dir)
            outcomes.append(o)
            for r in o.runs.values():  # free the signals once drawn
                r["result"] = _light(r["result"])
        runs_wall = time.perf_counter() - t0
        beyond["paper_runs"] = runner.count
        if tools and stop is None:
            from .core.crosscheck import crosscheck

            for sc in scs:
                if sc.kind == "closed_loop" and sc.ssp:
                    print(f"cross-check of the {sc.id} SSP archive (fmpy, libcosim)", file=sys.stderr)
                    checks.append(crosscheck(sc, runner._loop_for(sc), fmu_dir))
        t_arms = time.perf_counter()
        for sc in arms:
            o = run_scenario_outcome(sc, runner, sweeps=sweeps)
            draw_figures(o, fig_dir)
            signals = {n: r["result"] for n, r in o.runs.items() if r["result"] is not None}
            if signals:
                o.identical = figures.identical_runs(signals, n_joints_of(next(iter(signals.values()))))
                amplitude = reference_amplitude(runner._loop_for(sc), next(iter(signals.values())))
                if amplitude is not None:
                    beyond["amplitudes"][sc.id] = amplitude
            beyond["outcomes"].append(o)
            for r in o.runs.values():
                r["result"] = _light(r["result"])
        beyond["wall"] = time.perf_counter() - t_arms
        beyond["runs"] = runner.count - beyond["paper_runs"]
        if tools and stop is None:
            from .core.crosscheck import crosscheck

            for sc in arms:
                if sc.ssp:
                    print(f"cross-check of the {sc.id} SSP archive (fmpy, libcosim)", file=sys.stderr)
                    beyond["checks"].append(crosscheck(sc, runner._loop_for(sc), fmu_dir))
    finally:
        runner.close()
    wall = runs_wall
    data: dict[str, Any] = {
        "source": state,
        "stop_override": stop,
        "wall_time_s": wall,
        "runs": beyond["paper_runs"],
        "crosscheck_wall_time_s": time.perf_counter() - t0 - runs_wall,
        "scenarios": [outcome_json(o) for o in outcomes],
        "crosscheck": checks,
    }
    if arms:
        data["beyond"] = {
            "wall_time_s": beyond["wall"],
            "runs": beyond["runs"],
            "scenarios": [outcome_json(o) for o in beyond["outcomes"]],
            "reference_amplitude": beyond["amplitudes"],
            "crosscheck": beyond["checks"],
        }
    write_json(out_dir / "metrics.json", data)
    return write_markdown(outcomes, out_dir, runner, wall, checks, state, beyond)


def n_joints_of(res: SimulationResult) -> int:
    return res.meta.get("n_joints") or sum(1 for c in res.names if c.startswith("Controller.tau["))


def reference_amplitude(loop: ClosedLoop, res: SimulationResult) -> float | None:
    """The smallest amplitude over the joints of a sinusoidal reference (rad): the run's
    ``amplitude[i]`` or the trajectory FMU's default; ``None`` for another profile."""
    traj = loop.components["Trajectory"]
    params = res.meta.get("parameters", {}).get("Trajectory", {})
    profile = params.get("profile", traj.variables["profile"].start if "profile" in traj.variables else None)
    if profile is None or traj.enumeration_name("profile", int(profile)) != "sinusoid":
        return None
    amps = []
    for j in range(1, n_joints_of(res) + 1):
        name = f"amplitude[{j}]"
        if name not in traj.variables:
            return None
        amps.append(abs(float(params.get(name, traj.variables[name].start))))
    return min(amps) if amps else None


def _light(res: SimulationResult | None) -> SimulationResult | None:
    """Keep a result's metadata, drop its signals (the report needs only the metadata)."""
    if res is None:
        return None
    return SimulationResult({"time": res["time"][-1:]}, res.meta)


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
    runner = Runner(fmu_dir, stop=stop, total=len(sc.runs))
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
