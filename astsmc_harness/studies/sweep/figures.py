"""The figures of a study's summary (PNG, matplotlib), from its result rows.

``[[figures]]`` of a study file (``kind``):

``heatmap``    ``x``, ``y`` (grid parameters), ``metrics``, ``agg`` (``median``, ``mean``,
               ``min``, ``max``) over the rows sharing the cell (the other parameters): one
               panel per metric, log colour scale, values written in the cells.
``histogram``  ``metrics``, ``by`` (a column: ``run``, ``gain_condition_ok``, ...): one panel per
               metric, one step histogram per group (log bins when the values span decades).
``scatter``    ``x``, ``y`` (columns or metrics), ``color`` (a column with few values).

Parameter axes carry their units (``Controller.r [1/s]``) when the study's manifest lists them
(taken from the FMUs' model descriptions when the study ran).

Per-joint metrics named without a joint are combined over the joints
(:mod:`astsmc_harness.studies.sweep.columns`). Only successful runs are drawn.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402

from ...core import plot_style  # noqa: E402
from ...core.formatting import fmt  # noqa: E402
from .columns import finite, group_rows, is_metric, label, ok_rows, sorted_values, value  # noqa: E402

COLORS = [*plot_style.COLORS, "tab:gray", "tab:olive"]


_AGGREGATE: dict[str, Callable[[np.ndarray], Any]] = {
    "median": np.median,
    "mean": np.mean,
    "min": np.min,
    "max": np.max,
}


def _agg(values: np.ndarray, how: str) -> float:
    if values.size == 0:
        return float("nan")
    return float(_AGGREGATE[how](values))


def heatmap_figure(
    rows: Sequence[Mapping],
    x: str,
    y: str,
    metrics: Sequence[str],
    path: Path,
    agg: str = "median",
    title: str = "",
    units: Mapping[str, str] | None = None,
) -> Path:
    ok = ok_rows(rows)
    xs = sorted_values(r.get(x) for r in ok)
    ys = sorted_values(r.get(y) for r in ok)
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 3.9), squeeze=False)
    for ax, m in zip(axes[0], metrics, strict=True):
        cells: dict[tuple, list] = defaultdict(list)
        for r in ok:
            v = value(r, m)
            if v is not None and math.isfinite(float(v)):
                cells[(r.get(x), r.get(y))].append(float(v))
        grid = np.full((len(ys), len(xs)), np.nan)
        for (cx, cy), vals in cells.items():
            grid[ys.index(cy), xs.index(cx)] = _agg(np.array(vals), agg)
        finite = grid[np.isfinite(grid)]
        norm = (
            LogNorm(finite.min(), finite.max())
            if finite.size and finite.min() > 0 and finite.max() > finite.min()
            else Normalize()
        )
        im = ax.imshow(grid, origin="lower", cmap="viridis", norm=norm, aspect="auto")
        for i in range(len(ys)):
            for j in range(len(xs)):
                if math.isfinite(grid[i, j]):
                    light = isinstance(norm, LogNorm) and float(norm(grid[i, j])) > 0.6  # yellow end of viridis
                    ax.text(j, i, fmt(grid[i, j]), ha="center", va="center", fontsize=8, color="k" if light else "w")
        ax.set_xticks(range(len(xs)), [fmt(v) for v in xs])
        ax.set_yticks(range(len(ys)), [fmt(v) for v in ys])
        ax.set_xlabel(label(x, units))
        ax.set_ylabel(label(y, units))
        ax.set_title(f"{label(m)}\n{agg} over the other parameters", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.85)
    if title:
        fig.suptitle(title, fontsize=10)
    return plot_style.save_png(fig, path)


def _log_ok(a: np.ndarray) -> bool:
    return a.size > 0 and a.min() > 0 and a.max() / a.min() > 20


#: Styles that keep identical groups visible on top of each other (e.g. ASTSMCSC = ASTSMC).
_LINES = [("-", 2.6), ("--", 1.8), ("-.", 1.6), (":", 2.0), ("-", 1.2)]
_MARKERS = ["o", "x", "s", "+", "^", "D", "v", "*"]


def histogram_figure(
    rows: Sequence[Mapping],
    metrics: Sequence[str],
    by: str,
    path: Path,
    title: str = "",
    order: Sequence[Any] | None = None,
) -> Path:
    ok = ok_rows(rows)
    groups = group_rows(ok, by)
    if order:
        groups = {k: groups[k] for k in order if k in groups} | {k: v for k, v in groups.items() if k not in order}
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.6 * len(metrics), 4.0), squeeze=False)
    for ax, m in zip(axes[0], metrics, strict=True):
        every = finite(value(r, m) for r in ok)
        log = _log_ok(every)
        if every.size == 0:
            continue
        bins: np.ndarray | int = (
            np.geomspace(every.min(), every.max(), 40) if log else np.linspace(every.min(), every.max(), 40)
        )
        if every.min() == every.max():
            bins = 10
        for i, (g, grows) in enumerate(groups.items()):
            a = finite(value(r, m) for r in grows)
            if a.size == 0:
                continue
            ls, lw = _LINES[i % len(_LINES)]
            ax.hist(
                a,
                bins=bins,
                histtype="step",
                lw=lw,
                color=COLORS[i % len(COLORS)],
                ls=ls,
                label=f"{by}={g}: median {fmt(float(np.median(a)))} (n={a.size})"
                if by != "run"
                else f"{g}: median {fmt(float(np.median(a)))} (n={a.size})",
            )
        if log:
            ax.set_xscale("log")
        ax.set_xlabel(label(m))
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return plot_style.save_png(fig, path)


def scatter_figure(
    rows: Sequence[Mapping],
    x: str,
    y: str,
    color: str | None,
    path: Path,
    title: str = "",
    units: Mapping[str, str] | None = None,
) -> Path:
    ok = ok_rows(rows)
    groups = group_rows(ok, color) if color else {"": ok}
    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    all_x = finite(value(r, x) for r in ok)
    all_y = finite(value(r, y) for r in ok)
    for i, (g, grows) in enumerate(groups.items()):
        pts = [(value(r, x), value(r, y)) for r in grows]
        pts = [
            (float(a), float(b))
            for a, b in pts
            if a is not None and b is not None and math.isfinite(float(a)) and math.isfinite(float(b))
        ]
        if not pts:
            continue
        a = np.array(pts)
        marker = _MARKERS[i % len(_MARKERS)]
        ax.scatter(
            a[:, 0],
            a[:, 1],
            s=14 if marker in "x+" else 9,
            alpha=0.6,
            color=COLORS[i % len(COLORS)],
            marker=marker,
            facecolors="none" if marker in "sD^v" else None,
            label=(f"{color}={g}" if color != "run" else str(g)) if color else None,
        )
    if is_metric(x) and _log_ok(all_x):  # parameters keep the linear axis of their distribution
        ax.set_xscale("log")
    if is_metric(y) and _log_ok(all_y):
        ax.set_yscale("log")
    ax.set_xlabel(label(x, units))
    ax.set_ylabel(label(y, units))
    ax.grid(True, alpha=0.3)
    if color:
        ax.legend(fontsize=8, markerscale=2)
    ax.set_title(title or f"{label(y)} vs {label(x)}", fontsize=9)
    return plot_style.save_png(fig, path)


def draw_figure(
    spec: Mapping,
    rows: Sequence[Mapping],
    fig_dir: Path,
    run_order: Sequence[str],
    units: Mapping[str, str] | None = None,
) -> Path:
    kind = spec.get("kind")
    path = fig_dir / spec.get("file", f"{kind}.png")
    title = spec.get("title", "")
    if kind == "heatmap":
        return heatmap_figure(
            rows,
            spec["x"],
            spec["y"],
            spec.get("metrics", ["rms_e_ss"]),
            path,
            agg=spec.get("agg", "median"),
            title=title,
            units=units,
        )
    if kind == "histogram":
        by = spec.get("by", "run")
        return histogram_figure(
            rows,
            spec.get("metrics", ["rms_e_ss", "tv_tau"]),
            by,
            path,
            title=title,
            order=run_order if by == "run" else None,
        )
    if kind == "scatter":
        return scatter_figure(rows, spec["x"], spec["y"], spec.get("color"), path, title=title, units=units)
    raise ValueError(f"unknown figure kind {kind!r} (heatmap, histogram, scatter)")
