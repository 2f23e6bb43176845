"""The summary of a parameter study: ``summary.md`` with tables, and the figures
(:mod:`astsmc_harness.studies.sweep.figures`).

Written by ``python -m astsmc_harness sweep`` after the runs (and again, from the CSV alone, when
the command is repeated with every run done). Everything is computed from ``results.csv``;
per-joint metrics named without a joint are combined over the joints
(:mod:`astsmc_harness.studies.sweep.columns`).

``[[tables]]`` (``kind``):

``by``         ``column``, ``metrics``: median [10th–90th percentile] per value of the column.
``top``        ``metric``, ``n``, ``metrics``: the ``n`` best rows (lowest ``metric``).
``wins``       ``metrics``, ``among`` (runs, default all): per grid point and draw, which run has
               the lowest value; counts (only points where every run of ``among`` succeeded).
``same``       ``a``, ``b`` (runs), ``metrics``: largest relative difference between the two
               runs at the same point, and how many points agree exactly.
``reference``  ``where`` (``{column = value}``), ``metrics``: the matching rows and their rank
               among all successful rows (1 = lowest).
``sensitivity`` ``metrics``, ``parameters`` (default: the varied ones), ``runs``: Spearman's rank
               correlation ρ of each metric with each parameter, per run (+1: the metric grows
               with the parameter, 0: no monotonic relation).

Every summary starts with the per-run table (successes, failures, median [p10–p90] and max
of each kept metric) and ends with the failed runs and their errors.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...core.formatting import fmt
from ...core.metrics import PER_JOINT_KEYS, RUN_KEYS
from .columns import finite, group_rows, label, ok_rows, value
from .figures import draw_figure


def _stats(xs: Iterable[Any]) -> str:
    a = finite(xs)
    if a.size == 0:
        return "—"
    p10, p50, p90 = np.percentile(a, [10, 50, 90])
    return f"{fmt(p50)} [{fmt(p10)}–{fmt(p90)}]"


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|")

    lines = ["| " + " | ".join(map(cell, header)) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


def per_run_table(rows: Sequence[Mapping], runs: Sequence[str], metrics: Sequence[str]) -> str:
    keys = [m for m in metrics if m in PER_JOINT_KEYS] + [m for m in metrics if m not in PER_JOINT_KEYS]
    header = ["run", "ok", "failed"] + [
        f"{label(m)}: median [p10–p90] / max" if m in PER_JOINT_KEYS or m in RUN_KEYS else m for m in keys
    ]
    body = []
    for name in runs:
        rr = [r for r in rows if r.get("run") == name]
        ok = ok_rows(rr)
        line = [name, str(len(ok)), str(len(rr) - len(ok))]
        for m in keys:
            vals = [value(r, m) for r in ok]
            a = finite(vals)
            if m not in PER_JOINT_KEYS and m not in RUN_KEYS:  # a flag at the end of the run
                line.append(f"{100 * np.mean(a == 1):.0f} % true" if a.size else "—")
            else:
                line.append(f"{_stats(vals)} / {fmt(float(a.max())) if a.size else '—'}")
        body.append(line)
    return _markdown_table(header, body)


def by_table(rows: Sequence[Mapping], column: str, metrics: Sequence[str]) -> str:
    ok = ok_rows(rows)
    groups = group_rows(ok, column)
    header = [column, "runs"] + [f"{label(m)}: median [p10–p90]" for m in metrics]
    body = [[fmt(g), str(len(gr))] + [_stats(value(r, m) for r in gr) for m in metrics] for g, gr in groups.items()]
    return _markdown_table(header, body)


def top_table(rows: Sequence[Mapping], metric: str, n: int, metrics: Sequence[str], varied: Sequence[str]) -> str:
    ok = [r for r in ok_rows(rows) if value(r, metric) is not None and math.isfinite(float(value(r, metric)))]
    ok.sort(key=lambda r: float(value(r, metric)))
    header = ["#", "run"] + list(varied) + [label(m) for m in metrics]
    body = [
        [str(i + 1), str(r.get("run"))] + [fmt(r.get(v)) for v in varied] + [fmt(value(r, m)) for m in metrics]
        for i, r in enumerate(ok[:n])
    ]
    return _markdown_table(header, body)


def _points(rows: Sequence[Mapping]) -> dict[tuple, dict[str, Mapping]]:
    pts: dict[tuple, dict[str, Mapping]] = defaultdict(dict)
    for r in rows:
        pts[(r.get("grid_index"), r.get("draw"))][str(r.get("run"))] = r
    return pts


def wins_table(rows: Sequence[Mapping], metrics: Sequence[str], among: Sequence[str]) -> str:
    pts = _points(rows)
    header = ["metric", "points"] + [f"{n} best" for n in among] + ["ties"]
    body = []
    for m in metrics:
        counts = {n: 0 for n in among}
        ties = used = 0
        for runs in pts.values():
            if not all(n in runs and runs[n].get("status") == "ok" for n in among):
                continue
            vals = {n: value(runs[n], m) for n in among}
            if any(v is None or not math.isfinite(float(v)) for v in vals.values()):
                continue
            used += 1
            best = min(vals.values())
            winners = [n for n, v in vals.items() if v == best]
            if len(winners) > 1:
                ties += 1
            else:
                counts[winners[0]] += 1
        body.append(
            [label(m), str(used)]
            + [f"{counts[n]} ({100 * counts[n] / used:.0f} %)" if used else "0" for n in among]
            + [str(ties)]
        )
    return _markdown_table(header, body)


def same_table(rows: Sequence[Mapping], a: str, b: str, metrics: Sequence[str]) -> str:
    pts = _points(rows)
    header = ["metric", "points", "identical", "largest relative difference"]
    body = []
    for m in metrics:
        n = same = 0
        worst = 0.0
        for runs in pts.values():
            if a in runs and b in runs and runs[a].get("status") == runs[b].get("status") == "ok":
                va, vb = value(runs[a], m), value(runs[b], m)
                if va is None or vb is None:
                    continue
                n += 1
                same += va == vb
                scale = max(abs(float(va)), abs(float(vb)))
                if scale > 0:
                    worst = max(worst, abs(float(va) - float(vb)) / scale)
        body.append([label(m), str(n), str(same), fmt(worst)])
    return _markdown_table(header, body)


def reference_table(rows: Sequence[Mapping], where: Mapping[str, Any], metrics: Sequence[str]) -> str:
    ok = ok_rows(rows)
    match = [r for r in ok if all(r.get(k) == v for k, v in where.items())]
    header = ["run"] + [f"{label(m)} (rank of {len(ok)})" for m in metrics]
    body = []
    for r in match:
        line = [str(r.get("run_id"))]
        for m in metrics:
            v = value(r, m)
            allv = finite(value(x, m) for x in ok)
            rank = int(np.sum(allv < float(v))) + 1 if v is not None else None
            line.append(f"{fmt(v)} ({rank})")
        body.append(line)
    if not body:
        return "_no row matches " + ", ".join(f"{k} = {v}" for k, v in where.items()) + "_"
    return _markdown_table(header, body)


def sensitivity_table(
    rows: Sequence[Mapping], metrics: Sequence[str], parameters: Sequence[str], runs: Sequence[str]
) -> str:
    from scipy.stats import spearmanr

    header = ["run", "parameter"] + [f"ρ with {label(m)}" for m in metrics]
    body = []
    for name in runs:
        rr = [r for r in ok_rows(rows) if r.get("run") == name]
        for p in parameters:
            line = [name, p]
            for m in metrics:
                pairs = [(r.get(p), value(r, m)) for r in rr]
                pairs = [
                    (float(a), float(b))
                    for a, b in pairs
                    if isinstance(a, (int, float)) and b is not None and math.isfinite(float(b))
                ]
                if len(pairs) < 3 or len({a for a, _ in pairs}) < 2 or len({b for _, b in pairs}) < 2:
                    line.append("—")
                    continue
                rho = spearmanr([a for a, _ in pairs], [b for _, b in pairs]).statistic
                line.append(f"{rho:+.2f}")
            body.append(line)
    return _markdown_table(header, body)


def make_table(spec: Mapping, rows: Sequence[Mapping], varied: Sequence[str], runs: Sequence[str]) -> str:
    kind = spec.get("kind")
    metrics = spec.get("metrics", ["rms_e_ss", "tv_tau"])
    if kind == "by":
        return by_table(rows, spec["column"], metrics)
    if kind == "top":
        return top_table(rows, spec.get("metric", metrics[0]), int(spec.get("n", 10)), metrics, varied)
    if kind == "wins":
        return wins_table(rows, metrics, spec.get("among", list(runs)))
    if kind == "same":
        return same_table(rows, spec["a"], spec["b"], metrics)
    if kind == "reference":
        return reference_table(rows, spec["where"], metrics)
    if kind == "sensitivity":
        return sensitivity_table(rows, metrics, spec.get("parameters", list(varied)), spec.get("runs", list(runs)))
    raise ValueError(f"unknown table kind {kind!r} (by, top, wins, same, reference, sensitivity)")


def _default_title(spec: Mapping) -> str:
    kind = spec.get("kind")
    if kind == "by":
        return f"By {spec['column']}"
    if kind == "top":
        return f"The {spec.get('n', 10)} lowest {spec.get('metric', '')}"
    if kind == "wins":
        return "Best run per point"
    if kind == "same":
        return f"{spec['a']} vs {spec['b']}"
    return str(kind)


def _unit(key: str, units: Mapping[str, str]) -> str:
    return f" {units[key]}" if units.get(key) else ""


def write_summary(
    study, rows: Sequence[Mapping], fig_dir: str | Path, manifest: str | Path | None = None, command: str | None = None
) -> Path:
    """Write ``fig_dir/summary.md`` and the figures of ``study`` from its result rows."""
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    man = json.loads(Path(manifest).read_text()) if manifest and Path(manifest).exists() else {}
    units: dict[str, str] = man.get("units") or {}
    wanted = {p.run_id for p in study.points()}
    rows = [r for r in rows if r.get("run_id") in wanted]
    runs = [r.name for r in study.runs]
    exp = study.experiment
    n_ok = len(ok_rows(rows))
    lines = [f"# {study.title}", ""]
    if study.reductions:
        red = "; ".join(f"{k} = {v['used']} instead of {v['study']}" for k, v in study.reductions.items())
        lines += [f"> **REDUCED STUDY** — {red}. Not the study as its file declares it.", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [
        f"- study file: `{man.get('file', study.path)}`; scenario {study.scenario.id}; runs: {', '.join(runs)}",
        f"- experiment: {exp.start:g}–{exp.stop:g} s, step {exp.step:g} s, {exp.master}; "
        f"steady state t ≥ {exp.t_ss:g} s",
    ]
    if study.grid:
        lines.append(
            "- grid: "
            + "; ".join(f"`{k}` ∈ {{{', '.join(fmt(v) for v in vs)}}}{_unit(k, units)}" for k, vs in study.grid.items())
            + f" ({len(study.grid_points())} points)"
        )
    if study.draws is not None:
        lines.append(
            f"- Monte Carlo: {study.draws} draws, seed {study.seed}"
            + (f", per-draw seed → `{study.seed_parameter}`" if study.seed_parameter else "")
            + "; "
            + "; ".join(f"`{k}` ~ {d.describe()}{_unit(k, units)}" for k, d in study.distributions.items())
        )
    if study.set:
        lines.append("- fixed: " + ", ".join(f"`{k}` = {v}{_unit(k, units)}" for k, v in study.set.items()))
    lines.append(f"- results: {len(rows)} of {study.n_runs} runs recorded, {n_ok} ok, {len(rows) - n_ok} failed")
    for sess in man.get("sessions", [])[-3:]:
        lines.append(
            f"- session {sess.get('finished', '')}: {sess['ran']} runs in {sess['wall_s']:.0f} s = "
            f"{sess['runs_per_s']:.2f} runs/s ({sess['mode']}, {sess['batches']} tasks, {sess['failed']} failed)"
        )
    if man.get("fmu_sha256"):
        lines.append("- FMUs (sha256): " + ", ".join(f"{r} {d[:12]}" for r, d in man["fmu_sha256"].items()))
    lines += [
        "",
        "Per-joint metrics are combined over the joints: √Σ of squares for RMS values, Σ for totals "
        "(TV(τ), the chattering index), max for peaks (see `astsmc_harness/studies/sweep/columns.py`).",
        "",
    ]
    lines += ["## Per run", "", per_run_table(rows, runs, study.metrics), ""]
    varied = study.varied
    for spec in study.tables:
        lines += [f"## {spec.get('title') or _default_title(spec)}", "", make_table(spec, rows, varied, runs), ""]
    figs = []
    for spec in study.figures:
        figs.append((spec, draw_figure(spec, rows, fig_dir, runs, units)))
    if figs:
        lines += ["## Figures", ""]
        for spec, path in figs:
            cap = spec.get("title") or f"{spec['kind']}: " + ", ".join(
                str(spec[k]) for k in ("x", "y", "by", "color") if k in spec
            )
            lines += [f"![{cap}]({path.name})", ""]
    failed = [r for r in rows if r.get("status") != "ok"]
    lines += ["## Failed runs", ""]
    if failed:
        lines += [
            _markdown_table(["run id", "error"], [[str(r["run_id"]), str(r.get("error"))[:300]] for r in failed[:30]])
        ]
        if len(failed) > 30:
            lines.append(f"\n… and {len(failed) - 30} more (see results.csv)")
    else:
        lines.append("None.")
    if command:
        lines += ["", f"Regenerate: `{command}` (finished runs are read from the results; only missing runs are run)."]
    path = fig_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
