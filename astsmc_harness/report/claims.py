"""The paper's claims, checked against our numbers.

Each ``[[claims]]`` entry of a scenario file names a ``kind`` (one of :data:`CHECKS`), the
runs and metrics it compares and, where the paper gives no number, the criterion used
(``factor``, ``window``, ``tolerance``, ``threshold``, ``min_fraction``). The verdict is
computed here from the metrics and signals of the runs — never typed — and comes with the
numbers it rests on:

* ``holds``: every compared quantity (every metric, every joint) agrees with the claim;
* ``partly``: some do, some do not (the evidence says which);
* ``does not hold``: none does;
* ``not evaluated``: a run it needs is missing (e.g. a shortened report).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.formatting import fmt
from ..core.metrics import LABELS, RECOVERY_MM

HOLDS, PARTLY, FAILS, MISSING = "holds", "partly", "does not hold", "not evaluated"


@dataclass
class ClaimResult:
    id: str
    text: str
    verdict: str
    evidence: list[str] = field(default_factory=list)
    criterion: str = ""
    source: str = "paper"

    def as_dict(self) -> dict:
        return {
            "id": self.id,
            "text": self.text,
            "verdict": self.verdict,
            "evidence": self.evidence,
            "criterion": self.criterion,
            "source": self.source,
        }


def _verdict(flags: list[bool]) -> str:
    if not flags:
        return MISSING
    if all(flags):
        return HOLDS
    if any(flags):
        return PARTLY
    return FAILS


def _label(metric: str) -> str:
    return LABELS.get(metric, (metric, ""))[0]


def _joint_values(metrics: Mapping, metric: str) -> list[float]:
    if metric in metrics and not isinstance(metrics[metric], list):
        return [metrics[metric]]
    return [j[metric] for j in metrics["joints"]]


class Context:
    """What the checks may read: per run ``{"metrics": ..., "result": SimulationResult|None,
    "label": ...}``; per sweep ``{"parameter", "values", "runs": {name: [metrics per value]},
    "baseline": {name: metrics}}``; for 5.1 the :class:`~astsmc_harness.studies.surface_dynamics.SurfaceResult`."""

    def __init__(self, runs: Mapping[str, dict] | None = None, sweeps: Mapping[str, dict] | None = None, surface=None):
        self.runs = dict(runs or {})
        self.sweeps = dict(sweeps or {})
        self.surface = surface

    def metrics(self, run: str) -> dict:
        return self.runs[run]["metrics"]

    def label(self, run: str) -> str:
        return self.runs[run].get("label", run)

    def signal(self, run: str, name: str) -> tuple[np.ndarray, np.ndarray]:
        res = self.runs[run].get("result")
        if res is None:
            raise KeyError(f"signals of run {run} were not kept")
        return res["time"], res[name]


def _need(ctx: Context, *runs: str) -> list[str]:
    return [r for r in runs if r not in ctx.runs]


# ----- checks on metrics ------------------------------------------------------------------


def check_lowest(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    best, among = c["best"], list(c["among"])
    flags, ev = [], []
    for metric in c["metrics"]:
        values = {r: _joint_values(ctx.metrics(r), metric) for r in among}
        for j in range(len(values[best])):
            others = {r: v[j] for r, v in values.items() if r != best}
            ok = all(values[best][j] < x for x in others.values())
            flags.append(ok)
            parts = ", ".join(f"{ctx.label(r)} {fmt(values[r][j])}" for r in among)
            where = f", joint {j + 1}" if len(values[best]) > 1 else ""
            ev.append(f"{_label(metric)}{where}: {parts} → {'lowest' if ok else 'not lowest'}: {ctx.label(best)}")
    return flags, ev, f"{best} has the lowest value of each metric on each joint"


def check_lower(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    a, b = c["a"], c["b"]
    flags, ev = [], []
    for metric in c["metrics"]:
        va, vb = _joint_values(ctx.metrics(a), metric), _joint_values(ctx.metrics(b), metric)
        for j, (x, y) in enumerate(zip(va, vb, strict=True)):
            ok = x < y
            flags.append(ok)
            where = f", joint {j + 1}" if len(va) > 1 else ""
            ev.append(
                f"{_label(metric)}{where}: {ctx.label(a)} {_value(metric, x)} vs {ctx.label(b)} {_value(metric, y)} "
                f"→ {'lower' if ok else 'not lower'}"
            )
    return flags, ev, f"{a} below {b} for each metric and joint"


def _value(metric: str, x) -> str:
    """A metric's value in evidence; an infinite recovery time says what it means."""
    if metric == "recovery_s" and x is not None and math.isinf(x):
        return f"never (not back within {RECOVERY_MM:g} mm by the end of the run)"
    return fmt(x)


def check_greater(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    a, b, factor = c["a"], c["b"], float(c.get("factor", 1.0))
    flags, ev = [], []
    for metric in c["metrics"]:
        va, vb = _joint_values(ctx.metrics(a), metric), _joint_values(ctx.metrics(b), metric)
        for x, y in zip(va, vb, strict=True):
            ok = x is not None and y is not None and x >= factor * y
            flags.append(ok)
            ratio = x / y if (x is not None and y not in (None, 0)) else float("nan")
            ev.append(f"{_label(metric)}: {ctx.label(a)} {fmt(x)} vs {ctx.label(b)} {fmt(y)} (ratio {fmt(ratio)})")
    return flags, ev, f"{a} at least {factor:g}× {b}"


def check_comparable(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    among, factor = list(c["among"]), float(c["factor"])
    flags, ev = [], []
    for metric in c["metrics"]:
        values = {r: _joint_values(ctx.metrics(r), metric) for r in among}
        for j in range(len(values[among[0]])):
            col = [values[r][j] for r in among]
            ratio = max(col) / min(col) if min(col) > 0 else float("inf")
            ok = ratio <= factor
            flags.append(ok)
            parts = ", ".join(f"{ctx.label(r)} {fmt(values[r][j])}" for r in among)
            ev.append(f"{_label(metric)}, joint {j + 1}: {parts} (max/min {fmt(ratio)})")
    return flags, ev, f"largest/smallest ≤ {factor:g} on each joint"


def check_sweep_lowest(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    sw = ctx.sweeps[c["sweep"]]
    best, among = c["best"], list(c["among"])
    flags, ev = [], []
    holds_at: list[Any] = []
    fails_at: list[Any] = []
    for metric in c["metrics"]:
        base = {r: _joint_values(sw["baseline"][r], metric) for r in among}
        for value, m in zip(sw["values"], sw["runs"][best], strict=True):
            vb = _joint_values(m, metric)
            ok = all(vb[j] < base[r][j] for r in among for j in range(len(vb)))
            flags.append(ok)
            (holds_at if ok else fails_at).append(value)
            ev.append(
                f"{sw['parameter']} = {fmt(float(value))}: {_label(metric)} {best} "
                + "/".join(fmt(x) for x in vb)
                + " vs "
                + ", ".join(f"{r} " + "/".join(fmt(x) for x in base[r]) for r in among)
                + (" → lowest" if ok else " → not lowest")
            )
    summary = (
        f"lowest for {sw['parameter']} ∈ {{{', '.join(fmt(float(v)) for v in holds_at)}}}"
        if holds_at
        else "lowest for no value"
    )
    ev.insert(0, summary)
    return flags, ev, f"{best} lowest on every joint (joints separated by /), at each swept value"


# ----- checks on the signal L --------------------------------------------------------------


def check_rises_and_falls(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    t, L = ctx.signal(c["run"], "Controller.L")
    d = np.diff(L)
    rise, fall = float(np.sum(d[d > 0])), float(-np.sum(d[d < 0]))
    peak = float(np.max(L))
    frac = float(c.get("min_fraction", 0.05))
    ok_r, ok_f = rise >= frac * peak, fall >= frac * peak
    ev = [
        f"{ctx.label(c['run'])}: total rise of L {fmt(rise)}, total fall {fmt(fall)}, peak {fmt(peak)}, "
        f"L(T) {fmt(float(L[-1]))}; falls on {int(np.count_nonzero(d < 0))} of {len(d)} steps"
    ]
    return [ok_r and ok_f], ev, f"L rises and falls, each in total ≥ {frac:g} × its peak"


def check_never_falls(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    t, L = ctx.signal(c["run"], "Controller.L")
    d = np.diff(L)
    tol = 1e-12 * max(1.0, float(np.max(np.abs(L))))
    falls = int(np.count_nonzero(d < -tol))
    ev = [
        f"{ctx.label(c['run'])}: L from {fmt(float(L[0]))} to {fmt(float(L[-1]))}; steps where L falls: {falls}; "
        f"largest fall {fmt(float(-min(0.0, d.min())))}"
    ]
    return [falls == 0], ev, "L never decreases"


def _window_change(t: np.ndarray, L: np.ndarray, window: float) -> tuple[float, float, float]:
    t_end = float(t[-1])
    i0 = int(np.searchsorted(t, t_end - window - 1e-12))
    return float(L[i0]), float(L[-1]), float(t[i0])


def check_settles(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    t, L = ctx.signal(c["run"], "Controller.L")
    w, tol = float(c.get("window", 5.0)), float(c.get("tolerance", 0.01))
    a, b, ta = _window_change(t, L, w)
    rel = abs(b - a) / max(abs(b), 1e-300)
    ev = [
        f"{ctx.label(c['run'])}: L({fmt(ta)} s) = {fmt(a)}, L({fmt(float(t[-1]))} s) = {fmt(b)}: "
        f"relative change {fmt(rel)}"
    ]
    return [rel < tol], ev, f"L changes by less than {tol:g} (relative) over the last {w:g} s"


def check_keeps_growing(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    t, L = ctx.signal(c["run"], "Controller.L")
    w, tol = float(c.get("window", 5.0)), float(c.get("tolerance", 0.01))
    a, b, ta = _window_change(t, L, w)
    rel = (b - a) / max(abs(b), 1e-300)
    slope = (b - a) / w
    ev = [
        f"{ctx.label(c['run'])}: L({fmt(ta)} s) = {fmt(a)}, L({fmt(float(t[-1]))} s) = {fmt(b)}: "
        f"relative rise {fmt(rel)}, mean slope {fmt(slope)} 1/s"
    ]
    return [rel > tol], ev, f"L still rises by more than {tol:g} (relative) over the last {w:g} s"


def check_saturates_early(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    w = float(c.get("window", 2.0))
    flags, ev = [], []
    for run in c["runs"]:
        res = ctx.runs[run]["result"]
        t = res["time"]
        mask = t[:-1] < w
        parts = []
        any_sat = False
        j = 1
        while f"Controller.tau[{j}]" in res:
            tau, cmd = res[f"Controller.tau[{j}]"], res[f"Controller.tau_cmd[{j}]"]
            sat = np.abs(cmd - tau) > 1e-12 * np.maximum(1.0, np.abs(tau))
            st = float(np.sum(sat[:-1][mask] * np.diff(t)[mask]))
            any_sat |= st > 0
            parts.append(f"joint {j} {fmt(st)} s")
            j += 1
        flags.append(any_sat)
        ev.append(f"{ctx.label(run)}: time in saturation during the first {w:g} s: " + ", ".join(parts))
    return flags, ev, f"some joint saturates during the first {w:g} s, for each run"


def check_saturates_share(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    """Each run's command is beyond a limit (some joint) for at least ``min_share`` of the run
    (the run metric ``sat_share``)."""
    share = float(c.get("min_share", 0.05))
    flags, ev = [], []
    for run in c["runs"]:
        m = ctx.metrics(run)
        x = m.get("sat_share")
        ok = x is not None and not math.isnan(x) and x >= share
        flags.append(ok)
        text = "not recorded" if x is None else f"{100 * x:.1f} % of the run"
        episodes = m.get("sat_episodes")
        ev.append(
            f"{ctx.label(run)}: some joint's command beyond its limit for {text}"
            + (f" ({episodes} episodes)" if episodes is not None else "")
        )
    return flags, ev, f"some joint saturated for at least {100 * share:g} % of the run, for each run"


# ----- checks on 5.1 ----------------------------------------------------------------------


def _theta_curves(ctx: Context):
    curves = [cv for cv in ctx.surface.curves if cv.theta is not None]
    return sorted(curves, key=lambda cv: -cv.theta)  # from large θ to small θ


def check_surface_closer(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    metric, thr = c["metric"], float(c["threshold"])
    curves = _theta_curves(ctx)
    vals = [cv.metrics[metric] for cv in curves]
    mono = all(b < a for a, b in itertools.pairwise(vals))
    ev = ["; ".join(f"θ = {fmt(cv.theta)}: {metric} = {fmt(v)}" for cv, v in zip(curves, vals, strict=True))]
    return [mono, vals[-1] < thr], ev, f"{metric} decreases as θ decreases, and is < {thr:g} for the smallest θ"


def check_surface_faster(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    metric = c["metric"]
    curves = _theta_curves(ctx)
    vals = [cv.metrics[metric] for cv in curves]
    ft = next(cv for cv in ctx.surface.curves if cv.theta is None)
    mono = all((not math.isnan(b)) and (math.isnan(a) or b < a) for a, b in itertools.pairwise(vals))
    ev = [
        "; ".join(f"θ = {fmt(cv.theta)}: {metric} = {fmt(v)} s" for cv, v in zip(curves, vals, strict=True))
        + f"; fast terminal: {fmt(ft.metrics[metric])} s "
        f"(exact reaching time of e = 0: {fmt(ft.metrics['t_reach_exact'])} s)"
    ]
    return [mono], ev, f"{metric} (first time |e| ≤ threshold) decreases as θ decreases"


def check_surface_singularity(ctx: Context, c: dict) -> tuple[list[bool], list[str], str]:
    ft = next(cv for cv in ctx.surface.curves if cv.theta is None)
    at = ft.metrics["wp_dot_at"]
    grows = [at[k] for k in sorted(at, key=lambda s: -float(s))]
    ft_unbounded = all(b > 5 * a for a, b in itertools.pairwise(grows))
    curves = _theta_curves(ctx)
    bounded = all(math.isfinite(cv.metrics["max_abs_wp_dot"]) for cv in curves)
    ev = [
        "fast terminal |d/dt(c2 e^(1/3))| along its trajectory at |e| = "
        + ", ".join(f"{k}: {fmt(v)}" for k, v in sorted(at.items(), key=lambda kv: -float(kv[0])))
        + " (∝ |e|^(-1/3), unbounded as e → 0)",
        "proposed max |℘̇| along the trajectory: "
        + ", ".join(f"θ = {fmt(cv.theta)}: {fmt(cv.metrics['max_abs_wp_dot'])}" for cv in curves),
    ]
    return (
        [ft_unbounded, bounded],
        ev,
        "the terminal term's derivative grows without bound as e → 0; the proposed one stays finite",
    )


CHECKS: dict[str, Callable[[Context, dict], tuple[list[bool], list[str], str]]] = {
    "lowest": check_lowest,
    "lower": check_lower,
    "greater": check_greater,
    "comparable": check_comparable,
    "sweep_lowest": check_sweep_lowest,
    "rises_and_falls": check_rises_and_falls,
    "never_falls": check_never_falls,
    "settles": check_settles,
    "keeps_growing": check_keeps_growing,
    "saturates_early": check_saturates_early,
    "saturates_share": check_saturates_share,
    "surface_closer_with_smaller_theta": check_surface_closer,
    "surface_faster_with_smaller_theta": check_surface_faster,
    "surface_singularity": check_surface_singularity,
}


def _runs_needed(c: dict) -> list[str]:
    names = []
    for key in ("best", "a", "b", "run"):
        if key in c:
            names.append(c[key])
    for key in ("among", "runs"):
        names += list(c.get(key, []))
    return names


def evaluate(claim: dict, ctx: Context) -> ClaimResult:
    kind = claim.get("kind")
    if kind not in CHECKS:
        raise ValueError(f"claim {claim.get('id')}: unknown kind {kind!r} (known: {', '.join(CHECKS)})")
    base = ClaimResult(claim.get("id", kind), claim.get("text", ""), MISSING, source=claim.get("source", "paper"))
    if kind == "sweep_lowest":
        if claim["sweep"] not in ctx.sweeps:
            base.evidence = [f"sweep {claim['sweep']} was not run"]
            return base
    elif kind.startswith("surface"):
        if ctx.surface is None:
            base.evidence = ["5.1 was not computed"]
            return base
    else:
        missing = _need(ctx, *_runs_needed(claim))
        if missing:
            base.evidence = [f"runs not available: {', '.join(missing)}"]
            return base
    flags, evidence, criterion = CHECKS[kind](ctx, claim)
    base.verdict = _verdict(flags)
    base.evidence = evidence
    base.criterion = criterion
    return base


def evaluate_all(claims: list[dict], ctx: Context) -> list[ClaimResult]:
    return [evaluate(c, ctx) for c in claims]
