"""The summary of a parameter study: ``summary.md`` with tables and PNG figures.

Written by ``python -m astsmc_harness sweep`` after the runs (and again, from the CSV alone, when
the command is repeated with every run done). Everything is computed from ``results.csv``.

**Joints combined.** A per-joint metric named without a joint (``rms_e_ss``) means both joints
combined: the root sum of squares for RMS values (``rms_e_ss`` = RMS of ‖e‖ over the same
window, exactly), the sum for integrals and totals (``tv_tau`` = Σ_j TV(τ_j), ``iae``,
``tau_sq``), the maximum for peaks (``max_abs_e_ss``, ``peak_tau``, ``sat_time``). Name a
column to get one joint (``"rms_e_ss[1]"``).

``[[figures]]`` of a study file (``kind``):

``heatmap``    ``x``, ``y`` (grid parameters), ``metrics``, ``agg`` (``median``, ``mean``,
               ``min``, ``max``) over the rows sharing the cell (the other parameters): one
               panel per metric, log colour scale, values written in the cells.
``histogram``  ``metrics``, ``by`` (a column: ``run``, ``gain_condition_ok``, ...): one panel per
               metric, one step histogram per group (log bins when the values span decades).
``scatter``    ``x``, ``y`` (columns or metrics), ``color`` (a column with few values).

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

import math
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402

from .metrics import LABELS, PER_JOINT_KEYS, RUN_KEYS  # noqa: E402

COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:gray", "tab:olive"]
_SAVE = {"dpi": 110, "metadata": {"Software": None}}
_RSS = ("rms_e", "rms_e_ss", "rms_tau")
_MAX = ("max_abs_e_ss", "peak_tau", "sat_time")
COMBINE_TEXT = {"rss": "√Σ over joints", "sum": "Σ over joints", "max": "max over joints"}


def combine_rule(key: str) -> str:
    return "rss" if key in _RSS else "max" if key in _MAX else "sum"


def value(row: Mapping[str, Any], key: str) -> Any:
    """A column of ``row``, or a per-joint metric combined over the joints (see the module doc)."""
    if key in row:
        return row[key]
    if key in PER_JOINT_KEYS:
        vals = []
        j = 1
        while f"{key}[{j}]" in row:
            v = row[f"{key}[{j}]"]
            if v is None:
                return None
            vals.append(float(v))
            j += 1
        if not vals:
            return None
        rule = combine_rule(key)
        if rule == "rss":
            return math.sqrt(sum(v * v for v in vals))
        if rule == "max":
            return max(vals)
        return sum(vals)
    return None


def label(key: str) -> str:
    base = key.split("[", 1)[0]
    if base in LABELS:
        text, unit = LABELS[base]
        if key == base and key in PER_JOINT_KEYS:
            text += f" ({COMBINE_TEXT[combine_rule(key)]})"
        elif key != base:
            text += f", joint {key[len(base) + 1:-1]}"
        return f"{text} [{unit}]"
    return key


def fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "nan"
        if x == 0:
            return "0"
        return f"{x:.3g}"
    return str(x)


def _finite(xs: Iterable[Any]) -> np.ndarray:
    arr = np.array([float(x) for x in xs if isinstance(x, (int, float)) and not isinstance(x, bool)], dtype=float)
    return arr[np.isfinite(arr)]


def _stats(xs: Iterable[Any]) -> str:
    a = _finite(xs)
    if a.size == 0:
        return "—"
    p10, p50, p90 = np.percentile(a, [10, 50, 90])
    return f"{fmt(p50)} [{fmt(p10)}–{fmt(p90)}]"


def _ok(rows: Iterable[Mapping]) -> list[Mapping]:
    return [r for r in rows if r.get("status") == "ok"]


def _group_key(v: Any) -> Any:
    return "—" if v is None else v


def _sorted_values(vals: Iterable[Any]) -> list:
    uniq = list(dict.fromkeys(vals))
    try:
        return sorted(uniq)
    except TypeError:
        return uniq


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|")

    lines = ["| " + " | ".join(map(cell, header)) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, **_SAVE)
    plt.close(fig)
    return path


# ----- figures -----------------------------------------------------------------------------


def _agg(values: np.ndarray, how: str) -> float:
    if values.size == 0:
        return float("nan")
    return float({"median": np.median, "mean": np.mean, "min": np.min, "max": np.max}[how](values))


def heatmap_figure(rows: Sequence[Mapping], x: str, y: str, metrics: Sequence[str], path: Path, agg: str = "median",
                   title: str = "") -> Path:
    ok = _ok(rows)
    xs = _sorted_values(r.get(x) for r in ok)
    ys = _sorted_values(r.get(y) for r in ok)
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 3.9), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        cells: dict[tuple, list] = defaultdict(list)
        for r in ok:
            v = value(r, m)
            if v is not None and math.isfinite(float(v)):
                cells[(r.get(x), r.get(y))].append(float(v))
        grid = np.full((len(ys), len(xs)), np.nan)
        for (cx, cy), vals in cells.items():
            grid[ys.index(cy), xs.index(cx)] = _agg(np.array(vals), agg)
        finite = grid[np.isfinite(grid)]
        norm = LogNorm(finite.min(), finite.max()) if finite.size and finite.min() > 0 and finite.max() > finite.min() \
            else Normalize()
        im = ax.imshow(grid, origin="lower", cmap="viridis", norm=norm, aspect="auto")
        for i in range(len(ys)):
            for j in range(len(xs)):
                if math.isfinite(grid[i, j]):
                    light = isinstance(norm, LogNorm) and float(norm(grid[i, j])) > 0.6  # yellow end of viridis
                    ax.text(j, i, fmt(grid[i, j]), ha="center", va="center", fontsize=8, color="k" if light else "w")
        ax.set_xticks(range(len(xs)), [fmt(v) for v in xs])
        ax.set_yticks(range(len(ys)), [fmt(v) for v in ys])
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"{label(m)}\n{agg} over the other parameters", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.85)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def _groups(rows: Sequence[Mapping], by: str) -> dict[Any, list[Mapping]]:
    out: dict[Any, list[Mapping]] = {}
    for r in rows:
        out.setdefault(_group_key(r.get(by)), []).append(r)
    order = _sorted_values(out) if by != "run" else list(out)
    return {k: out[k] for k in order}


def _log_ok(a: np.ndarray) -> bool:
    return a.size > 0 and a.min() > 0 and a.max() / a.min() > 20


def _is_metric(key: str) -> bool:
    return key.split("[", 1)[0] in PER_JOINT_KEYS or key in RUN_KEYS


#: Styles that keep identical groups visible on top of each other (e.g. ASTSMCSC = ASTSMC).
_LINES = [("-", 2.6), ("--", 1.8), ("-.", 1.6), (":", 2.0), ("-", 1.2)]
_MARKERS = ["o", "x", "s", "+", "^", "D", "v", "*"]


def histogram_figure(rows: Sequence[Mapping], metrics: Sequence[str], by: str, path: Path, title: str = "",
                     order: Sequence[Any] | None = None) -> Path:
    ok = _ok(rows)
    groups = _groups(ok, by)
    if order:
        groups = {k: groups[k] for k in order if k in groups} | {k: v for k, v in groups.items() if k not in order}
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.6 * len(metrics), 4.0), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        every = _finite(value(r, m) for r in ok)
        log = _log_ok(every)
        if every.size == 0:
            continue
        bins = np.geomspace(every.min(), every.max(), 40) if log else np.linspace(every.min(), every.max(), 40)
        if every.min() == every.max():
            bins = 10
        for i, (g, grows) in enumerate(groups.items()):
            a = _finite(value(r, m) for r in grows)
            if a.size == 0:
                continue
            ls, lw = _LINES[i % len(_LINES)]
            ax.hist(a, bins=bins, histtype="step", lw=lw, color=COLORS[i % len(COLORS)], ls=ls,
                    label=f"{by}={g}: median {fmt(float(np.median(a)))} (n={a.size})" if by != "run"
                    else f"{g}: median {fmt(float(np.median(a)))} (n={a.size})")
        if log:
            ax.set_xscale("log")
        ax.set_xlabel(label(m))
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def scatter_figure(rows: Sequence[Mapping], x: str, y: str, color: str | None, path: Path, title: str = "") -> Path:
    ok = _ok(rows)
    groups = _groups(ok, color) if color else {"": ok}
    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    all_x = _finite(value(r, x) for r in ok)
    all_y = _finite(value(r, y) for r in ok)
    for i, (g, grows) in enumerate(groups.items()):
        pts = [(value(r, x), value(r, y)) for r in grows]
        pts = [(float(a), float(b)) for a, b in pts if a is not None and b is not None
               and math.isfinite(float(a)) and math.isfinite(float(b))]
        if not pts:
            continue
        a = np.array(pts)
        marker = _MARKERS[i % len(_MARKERS)]
        ax.scatter(a[:, 0], a[:, 1], s=14 if marker in "x+" else 9, alpha=0.6, color=COLORS[i % len(COLORS)], marker=marker,
                   facecolors="none" if marker in "sD^v" else None,
                   label=(f"{color}={g}" if color != "run" else str(g)) if color else None)
    if _is_metric(x) and _log_ok(all_x):  # parameters keep the linear axis of their distribution
        ax.set_xscale("log")
    if _is_metric(y) and _log_ok(all_y):
        ax.set_yscale("log")
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(y))
    ax.grid(True, alpha=0.3)
    if color:
        ax.legend(fontsize=8, markerscale=2)
    ax.set_title(title or f"{label(y)} vs {label(x)}", fontsize=9)
    return _save(fig, path)


def draw_figure(spec: Mapping, rows: Sequence[Mapping], fig_dir: Path, run_order: Sequence[str]) -> Path:
    kind = spec.get("kind")
    path = fig_dir / spec.get("file", f"{kind}.png")
    title = spec.get("title", "")
    if kind == "heatmap":
        return heatmap_figure(rows, spec["x"], spec["y"], spec.get("metrics", ["rms_e_ss"]), path,
                              agg=spec.get("agg", "median"), title=title)
    if kind == "histogram":
        by = spec.get("by", "run")
        return histogram_figure(rows, spec.get("metrics", ["rms_e_ss", "tv_tau"]), by, path, title=title,
                                order=run_order if by == "run" else None)
    if kind == "scatter":
        return scatter_figure(rows, spec["x"], spec["y"], spec.get("color"), path, title=title)
    raise ValueError(f"unknown figure kind {kind!r} (heatmap, histogram, scatter)")


# ----- tables ------------------------------------------------------------------------------


def per_run_table(rows: Sequence[Mapping], runs: Sequence[str], metrics: Sequence[str]) -> str:
    keys = [m for m in metrics if m in PER_JOINT_KEYS] + [m for m in metrics if m not in PER_JOINT_KEYS]
    header = ["run", "ok", "failed"] + [f"{label(m)}: median [p10–p90] / max" if m in PER_JOINT_KEYS or m in RUN_KEYS
                                        else m for m in keys]
    body = []
    for name in runs:
        rr = [r for r in rows if r.get("run") == name]
        ok = _ok(rr)
        line = [name, str(len(ok)), str(len(rr) - len(ok))]
        for m in keys:
            vals = [value(r, m) for r in ok]
            a = _finite(vals)
            if m not in PER_JOINT_KEYS and m not in RUN_KEYS:  # a flag at the end of the run
                line.append(f"{100 * np.mean(a == 1):.0f} % true" if a.size else "—")
            else:
                line.append(f"{_stats(vals)} / {fmt(float(a.max())) if a.size else '—'}")
        body.append(line)
    return _markdown_table(header, body)


def by_table(rows: Sequence[Mapping], column: str, metrics: Sequence[str]) -> str:
    ok = _ok(rows)
    groups = _groups(ok, column)
    header = [column, "runs"] + [f"{label(m)}: median [p10–p90]" for m in metrics]
    body = [[fmt(g), str(len(gr))] + [_stats(value(r, m) for r in gr) for m in metrics] for g, gr in groups.items()]
    return _markdown_table(header, body)


def top_table(rows: Sequence[Mapping], metric: str, n: int, metrics: Sequence[str], varied: Sequence[str]) -> str:
    ok = [r for r in _ok(rows) if value(r, metric) is not None and math.isfinite(float(value(r, metric)))]
    ok.sort(key=lambda r: float(value(r, metric)))
    header = ["#", "run"] + list(varied) + [label(m) for m in metrics]
    body = [[str(i + 1), str(r.get("run"))] + [fmt(r.get(v)) for v in varied] + [fmt(value(r, m)) for m in metrics]
            for i, r in enumerate(ok[:n])]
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
        body.append([label(m), str(used)] + [f"{counts[n]} ({100 * counts[n] / used:.0f} %)" if used else "0"
                                             for n in among] + [str(ties)])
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
    ok = _ok(rows)
    match = [r for r in ok if all(r.get(k) == v for k, v in where.items())]
    header = ["run"] + [f"{label(m)} (rank of {len(ok)})" for m in metrics]
    body = []
    for r in match:
        line = [str(r.get("run_id"))]
        for m in metrics:
            v = value(r, m)
            allv = _finite(value(x, m) for x in ok)
            rank = int(np.sum(allv < float(v))) + 1 if v is not None else None
            line.append(f"{fmt(v)} ({rank})")
        body.append(line)
    if not body:
        return "_no row matches " + ", ".join(f"{k} = {v}" for k, v in where.items()) + "_"
    return _markdown_table(header, body)


def sensitivity_table(rows: Sequence[Mapping], metrics: Sequence[str], parameters: Sequence[str],
                      runs: Sequence[str]) -> str:
    from scipy.stats import spearmanr

    header = ["run", "parameter"] + [f"ρ with {label(m)}" for m in metrics]
    body = []
    for name in runs:
        rr = [r for r in _ok(rows) if r.get("run") == name]
        for p in parameters:
            line = [name, p]
            for m in metrics:
                pairs = [(r.get(p), value(r, m)) for r in rr]
                pairs = [(float(a), float(b)) for a, b in pairs if isinstance(a, (int, float)) and b is not None
                         and math.isfinite(float(b))]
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


# ----- the summary -------------------------------------------------------------------------


def write_summary(study, rows: Sequence[Mapping], fig_dir: str | Path, manifest: str | Path | None = None,
                  command: str | None = None) -> Path:
    """Write ``fig_dir/summary.md`` and the figures of ``study`` from its result rows."""
    import json

    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    man = json.loads(Path(manifest).read_text()) if manifest and Path(manifest).exists() else {}
    wanted = {p.run_id for p in study.points()}
    rows = [r for r in rows if r.get("run_id") in wanted]
    runs = [r.name for r in study.runs]
    exp = study.experiment
    n_ok = len(_ok(rows))
    lines = [f"# {study.title}", ""]
    if study.reductions:
        red = "; ".join(f"{k} = {v['used']} instead of {v['study']}" for k, v in study.reductions.items())
        lines += [f"> **REDUCED STUDY** — {red}. Not the study as its file declares it.", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [
        f"- study file: `{man.get('file', study.path)}`; scenario {study.scenario.id}; runs: {', '.join(runs)}",
        f"- experiment: {exp.start:g}–{exp.stop:g} s, step {exp.step:g} s, {exp.master}; steady state t ≥ {exp.t_ss:g} s",
    ]
    if study.grid:
        lines.append("- grid: " + "; ".join(f"`{k}` ∈ {{{', '.join(fmt(v) for v in vs)}}}" for k, vs in study.grid.items())
                     + f" ({len(study.grid_points())} points)")
    if study.draws is not None:
        lines.append(f"- Monte Carlo: {study.draws} draws, seed {study.seed}"
                     + (f", per-draw seed → `{study.seed_parameter}`" if study.seed_parameter else "") + "; "
                     + "; ".join(f"`{k}` ~ {d.describe()}" for k, d in study.distributions.items()))
    if study.set:
        lines.append("- fixed: " + ", ".join(f"`{k}` = {v}" for k, v in study.set.items()))
    lines.append(f"- results: {len(rows)} of {study.n_runs} runs recorded, {n_ok} ok, {len(rows) - n_ok} failed")
    for sess in man.get("sessions", [])[-3:]:
        lines.append(f"- session {sess.get('finished', '')}: {sess['ran']} runs in {sess['wall_s']:.0f} s = "
                     f"{sess['runs_per_s']:.2f} runs/s ({sess['mode']}, {sess['batches']} tasks, {sess['failed']} failed)")
    if man.get("fmu_sha256"):
        lines.append("- FMUs (sha256): " + ", ".join(f"{r} {d[:12]}" for r, d in man["fmu_sha256"].items()))
    lines += ["", "Per-joint metrics are combined over the joints: √Σ of squares for RMS values, Σ for totals "
              "(TV(τ), the chattering index), max for peaks (see `astsmc_harness/sweep_report.py`).", ""]
    lines += ["## Per run", "", per_run_table(rows, runs, study.metrics), ""]
    varied = study.varied
    for spec in study.tables:
        lines += [f"## {spec.get('title') or _default_title(spec)}", "", make_table(spec, rows, varied, runs), ""]
    figs = []
    for spec in study.figures:
        figs.append((spec, draw_figure(spec, rows, fig_dir, runs)))
    if figs:
        lines += ["## Figures", ""]
        for spec, path in figs:
            cap = spec.get("title") or f"{spec['kind']}: " + ", ".join(
                str(spec[k]) for k in ("x", "y", "by", "color") if k in spec)
            lines += [f"![{cap}]({path.name})", ""]
    failed = [r for r in rows if r.get("status") != "ok"]
    lines += ["## Failed runs", ""]
    if failed:
        lines += [_markdown_table(["run id", "error"], [[str(r["run_id"]), str(r.get("error"))[:300]] for r in failed[:30]])]
        if len(failed) > 30:
            lines.append(f"\n… and {len(failed) - 30} more (see results.csv)")
    else:
        lines.append("None.")
    if command:
        lines += ["", f"Regenerate: `{command}` (finished runs are read from the results; only missing runs are run)."]
    path = fig_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
