"""What the analyses over a study's runs share (the tuner, :mod:`astsmc_harness.studies.tuning`,
and the sensitivity analysis, :mod:`astsmc_harness.studies.sensitivity`): the parameter ranges
they search or sample (``{"Component.name" = {low, high, log}}`` tables), the cost of a run
(``[tune.cost]``), the study they run on, and the head of their summary."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.scenario import split_key
from .sweep import Study, StudyError

COST_KEYS = {"rms_e_ss", "tv_tau", "sat_time", "aggregate"}

DEFAULT_WEIGHTS = {"rms_e_ss": 1.0, "tv_tau": 1e-6, "sat_time": 0.01}

AGGREGATES = ("mean", "median", "max")

#: Metrics every tuning run keeps (the cost's terms and the FMU's own verdict on (11)).
COST_METRICS = ("rms_e_ss", "tv_tau", "sat_time")


@dataclass(frozen=True)
class SearchParam:
    key: str
    low: float
    high: float
    log: bool = False


#: How a cost combines its draws (``[tune.cost] aggregate``).
_COMBINE: dict[str, Callable[[np.ndarray], Any]] = {"mean": np.mean, "median": np.median, "max": np.max}


@dataclass(frozen=True)
class Cost:
    weights: dict
    aggregate: str = "mean"

    def terms(self, row: Mapping[str, Any], n_joints: int, duration: float) -> dict[str, float]:
        e = math.sqrt(sum(float(row[f"rms_e_ss[{j}]"]) ** 2 for j in range(1, n_joints + 1)))
        tv = sum(float(row[f"tv_tau[{j}]"]) for j in range(1, n_joints + 1)) / duration
        sat = sum(float(row[f"sat_time[{j}]"]) for j in range(1, n_joints + 1)) / duration
        return {"e_ss": e, "tv_per_s": tv, "sat_share": sat}

    def value(self, t: Mapping[str, float]) -> float:
        w = self.weights
        return w["rms_e_ss"] * t["e_ss"] + w["tv_tau"] * t["tv_per_s"] + w["sat_time"] * t["sat_share"]

    def combine(self, values: Sequence[float]) -> float:
        a = np.asarray(values, dtype=float)
        return float(_COMBINE[self.aggregate](a))

    def describe(self) -> str:
        w = self.weights
        return (
            f"J = {w['rms_e_ss']:g}·e_ss + {w['tv_tau']:g}·TV/T + {w['sat_time']:g}·t_sat/T per draw, "
            f"{self.aggregate} over the draws"
        )


class StudyAnalysis:
    """What an analysis run on a study's draws (tuning, sensitivity) says of its study."""

    study: Study

    @property
    def name(self) -> str:
        return self.study.name

    @property
    def duration(self) -> float:
        """The length of each run [s]."""
        return self.study.experiment.stop - self.study.experiment.start


def table_number(spec: Mapping, key: str, where: str, kind=float, minimum=None):
    """``spec[key]`` as a number of ``kind`` (at least ``minimum``), else a :class:`StudyError` naming ``where``."""
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (kind is int and not float(v).is_integer()):
        raise StudyError(f"{where}: {key} must be {'an integer' if kind is int else 'a number'}")
    v = kind(v)
    if minimum is not None and v < minimum:
        raise StudyError(f"{where}: {key} must be >= {minimum}")
    return v


def search_params(table: Mapping[str, Any] | None, where: str) -> list[SearchParam]:
    """The parameters of a ``{"Component.name" = {low, high, log}}`` table (``where`` names it)."""
    params = []
    for key, spec in (table or {}).items():
        split_key(key, where)
        w = f"{where} {key}"
        if not isinstance(spec, Mapping) or set(spec) - {"low", "high", "log"} or not {"low", "high"} <= set(spec):
            raise StudyError(f"{w}: expected {{low = ..., high = ..., log = false}}")
        low, high = table_number(spec, "low", w), table_number(spec, "high", w)
        log = bool(spec.get("log", False))
        if not low < high or (log and low <= 0):
            raise StudyError(f"{w}: needs low < high" + (" and low > 0 (log)" if log else ""))
        params.append(SearchParam(key, low, high, log))
    return params


def parse_cost(spec: Mapping[str, Any] | None, where: str) -> Cost:
    """A ``[tune.cost]`` table (weights ``rms_e_ss``, ``tv_tau``, ``sat_time``, ``aggregate``)."""
    cost_spec = dict(spec or {})
    unknown = set(cost_spec) - COST_KEYS
    if unknown:
        raise StudyError(f"{where}: unknown keys {sorted(unknown)} (known: {', '.join(sorted(COST_KEYS))})")
    weights = dict(DEFAULT_WEIGHTS)
    for k in DEFAULT_WEIGHTS:
        if k in cost_spec:
            weights[k] = table_number(cost_spec, k, where, minimum=0.0)
    agg = cost_spec.get("aggregate", "mean")
    if agg not in AGGREGATES:
        raise StudyError(f"{where} aggregate: one of {', '.join(AGGREGATES)}")
    return Cost(weights, agg)


def joint_count(rows: Sequence[Mapping]) -> int:
    """The number of joints of results rows (their ``rms_e_ss[j]`` columns)."""
    return max(
        (int(m.group(1)) for r in rows[:1] for k in r if (m := re.fullmatch(r"rms_e_ss\[(\d+)\]", k))), default=0
    )


def summary_head(title: str, study, command: str) -> list[str]:
    """The first lines of a study's summary.md: its title, the command that wrote it and, for
    a reduced study, what was reduced."""
    lines = [f"# {title}", "", f"Generated by `{command}`.", ""]
    if study.reductions:
        lines += [
            "**REDUCED STUDY**: "
            + ", ".join(f"{k} = {r['used']:g} instead of {r['study']:g}" for k, r in study.reductions.items()),
            "",
        ]
    return lines
