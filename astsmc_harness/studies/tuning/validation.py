"""The held-out validation of a tuning: the tuned gains, the defaults and the study's other
runs on draws the tuning never saw, and the verdict on over-fitting."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ...core import gain_condition
from ..sweep import STATUS_OK, StudyError, StudyRun, read_results, run_study
from .search import run_costs
from .study import TUNED, TuneStudy, load_fmu_defaults, sub_study, trial_run, with_fmu_defaults


def validation_runs(ts: TuneStudy, best_params: Mapping[str, Any]) -> list[StudyRun]:
    """The tuned gains, then every run of the study (the tuned run itself with its defaults)."""
    return [trial_run(ts, f"{ts.run.name}-{TUNED}", best_params, f"{ts.run.label} (tuned)")] + list(ts.study.runs)


def validate(ts: TuneStudy, best_params: Mapping[str, Any], out_dir: Path, run_kw: Mapping[str, Any]) -> dict:
    """Held-out draws (``[validation]`` seed) for every validation run, and the tuning draws for
    the tuned and default gains; per run its cost (mean and spread), terms and metric medians."""
    runs = validation_runs(ts, best_params)
    load_fmu_defaults(ts, run_kw.get("fmu_dir"))
    v = ts.validation
    if v is None:
        raise StudyError(f"tune study {ts.name}: no [validation] table to validate with")
    held = sub_study(ts, runs, seed=v.seed, draws=v.draws)
    s = run_study(held, out_dir / "validation", progress=False, **run_kw)
    rows_h = read_results(s.results)
    ins = sub_study(ts, runs[:2])
    s2 = run_study(ins, out_dir / "validation-tuning-draws", progress=False, **run_kw)
    rows_i = read_results(s2.results)
    names = [r.name for r in runs]
    out = {
        "runs": names,
        "labels": {r.name: r.label for r in runs},
        "held_out": {},
        "tuning": {},
        "draws": v.draws,
        "seed": v.seed,
        "tuning_draws": ts.study.n_draws,
        "tuning_seed": ts.study.seed,
    }
    for key, rows in (("held_out", rows_h), ("tuning", rows_i)):
        rows = [r for r in rows if str(r["run"]) in names]
        costs = run_costs(ts, rows)
        for name, d in costs.items():
            by_draw = dict(zip(d["draws"], d["values"], strict=True))
            metric_rows = [r for r in rows if str(r["run"]) == name and r.get("status") == STATUS_OK]
            d["by_draw"] = by_draw
            d["p10"], d["p90"] = (
                (float(np.percentile(d["values"], 10)), float(np.percentile(d["values"], 90)))
                if d["values"]
                else (None, None)
            )
            d["mean"] = float(np.mean(d["values"])) if d["values"] else None
            d["metrics"] = {
                k: float(np.median([float(r[k]) for r in metric_rows]))
                for k in (metric_rows[0] if metric_rows else {})
                if "[" in k and _is_float(metric_rows[0][k])
            }
            ctrl = with_fmu_defaults(
                ts, "Controller", next(p for p in held.points() if p.run == name).parameters.get("Controller", {})
            )
            d["condition_holds"] = (
                gain_condition.holds(gain_condition.condition(ctrl))
                if str(ctrl.get("controller", "")).startswith("ASTSMC")
                else None
            )  # (11) is a condition of ASTSMC/ASTSMCSC only
        out[key] = costs
    out["verdict"] = verdict(ts, out)
    return out


def _is_float(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def verdict(ts: TuneStudy, v: Mapping) -> dict[str, Any]:
    """Did tuning help on the held-out draws, and does it over-fit the tuning draws?"""
    tuned, default = f"{ts.run.name}-{TUNED}", ts.run.name
    h, i = v["held_out"], v["tuning"]
    need = [
        h.get(tuned, {}).get("mean"),
        h.get(default, {}).get("mean"),
        i.get(tuned, {}).get("mean"),
        i.get(default, {}).get("mean"),
    ]
    if any(x is None for x in need):
        return {"text": "not judged: a validation run failed (see the tables)", "overfit": None, "helped": None}
    ht, hd, it, id_ = need
    common = sorted(set(h[tuned]["by_draw"]) & set(h[default]["by_draw"]))
    wins = sum(1 for d in common if h[tuned]["by_draw"][d] < h[default]["by_draw"][d])
    gap_t = (ht - it) / it if it else math.inf
    gap_d = (hd - id_) / id_ if id_ else math.inf
    helped = ht < hd
    # Over-fit: the tuned gains lose on unseen draws much more of their advantage than the
    # defaults' own change between the two sets of draws explains.
    overfit = (not helped) or (gap_t - gap_d > 0.10 and gap_t > 0.10)
    text = (
        f"held-out mean cost {ht:.4g} (tuned) vs {hd:.4g} (defaults): tuned better in {wins} of {len(common)} "
        f"held-out draws; from tuning to held-out draws the mean cost changed by {100 * gap_t:+.1f} % (tuned) and "
        f"{100 * gap_d:+.1f} % (defaults). "
    )
    if not helped:
        text += "TUNING DID NOT HELP on held-out draws: the tuned gains are no better than the defaults there."
    elif overfit:
        text += (
            "TUNING OVER-FITS: the tuned gains are still better than the defaults on held-out draws, but lose "
            "more than 10 % of their cost on draws the tuning never saw, more than the defaults do."
        )
    else:
        text += "No sign of over-fitting: the advantage holds on draws the tuning never saw."
    return {
        "text": text,
        "overfit": bool(overfit),
        "helped": bool(helped),
        "wins": wins,
        "draws": len(common),
        "gap_tuned": gap_t,
        "gap_default": gap_d,
    }
