"""Reading a study's result rows: a column, or a per-joint metric combined over the joints;
the rows that succeeded, grouped; labels and number formatting (for the tables and figures).

**Joints combined.** A per-joint metric named without a joint (``rms_e_ss``) means both joints
combined: the root sum of squares for RMS values (``rms_e_ss`` = RMS of ‖e‖ over the same
window, exactly), the sum for integrals and totals (``tv_tau`` = Σ_j TV(τ_j), ``iae``,
``tau_sq``), the maximum for peaks (``max_abs_e_ss``, ``peak_tau``, ``sat_time``). Name a
column to get one joint (``"rms_e_ss[1]"``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ...core.metrics import LABELS, PER_JOINT_KEYS, RUN_KEYS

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


def label(key: str, units: Mapping[str, str] | None = None) -> str:
    """An axis label: a metric's text and unit, or a parameter's name with its unit from
    ``units`` (the FMUs' model descriptions, kept in the study's manifest)."""
    base = key.split("[", 1)[0]
    if base in LABELS:
        text, unit = LABELS[base]
        if key == base and key in PER_JOINT_KEYS:
            text += f" ({COMBINE_TEXT[combine_rule(key)]})"
        elif key != base:
            text += f", joint {key[len(base) + 1 : -1]}"
        return f"{text} [{unit}]"
    if units and units.get(key):
        return f"{key} [{units[key]}]"
    return key


def finite(xs: Iterable[Any]) -> np.ndarray:
    arr = np.array([float(x) for x in xs if isinstance(x, (int, float)) and not isinstance(x, bool)], dtype=float)
    return arr[np.isfinite(arr)]


def ok_rows(rows: Iterable[Mapping]) -> list[Mapping]:
    return [r for r in rows if r.get("status") == "ok"]


def group_key(v: Any) -> Any:
    return "—" if v is None else v


def sorted_values(vals: Iterable[Any]) -> list:
    uniq = list(dict.fromkeys(vals))
    try:
        return sorted(uniq)
    except TypeError:
        return uniq


def group_rows(rows: Sequence[Mapping], by: str) -> dict[Any, list[Mapping]]:
    out: dict[Any, list[Mapping]] = {}
    for r in rows:
        out.setdefault(group_key(r.get(by)), []).append(r)
    order = sorted_values(out) if by != "run" else list(out)
    return {k: out[k] for k in order}


def is_metric(key: str) -> bool:
    return key.split("[", 1)[0] in PER_JOINT_KEYS or key in RUN_KEYS
