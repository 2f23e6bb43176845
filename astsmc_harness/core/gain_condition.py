"""The gain condition (11) of Theorem 1, ``9 k1² k2² + 8 k2² k3 < 4 k3 k4`` on every joint.

A port of the controller's own evaluation (``src/control/gain_condition.rs``), so that a tuner
can know before a run whether a gain set satisfies (11) and by how much. The controller FMU
reports the same verdict as its output ``gain_condition_ok``;
``tests/python/test_tune.py`` checks that the two agree on gain sets on both sides.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .values import number

GAINS = ("k1", "k2", "k3", "k4")


@dataclass(frozen=True)
class JointCondition:
    lhs: float  # 9 k1² k2² + 8 k2² k3
    rhs: float  # 4 k3 k4
    holds: bool  # lhs < rhs and every gain positive

    @property
    def margin(self) -> float:
        """``(lhs - rhs) / rhs``: negative where (11) holds (a constraint ``<= 0``), scale-free."""
        return (self.lhs - self.rhs) / self.rhs if self.rhs > 0 else float("inf")


def joint_condition(k1: float, k2: float, k3: float, k4: float) -> JointCondition:
    lhs = 9.0 * k1 * k1 * k2 * k2 + 8.0 * k2 * k2 * k3
    rhs = 4.0 * k3 * k4
    positive = k1 > 0 and k2 > 0 and k3 > 0 and k4 > 0
    return JointCondition(lhs, rhs, positive and lhs < rhs)


def _per_joint(value: Any, n: int) -> list[float]:
    if isinstance(value, (list, tuple)):
        vals = [number(v, "gain") for v in value]
        return vals if len(vals) == n else (vals * n)[:n] if len(vals) == 1 else vals
    return [number(value, "gain")] * n


def condition(controller: Mapping[str, Any]) -> list[JointCondition]:
    """(11) per joint for a controller's parameter table (``{"k1": [1, 1], ...}``; a scalar sets
    every joint; an element ``"k1[2]"`` overrides one joint)."""
    n = 1
    for g in GAINS:
        v = controller.get(g)
        if isinstance(v, (list, tuple)):
            n = max(n, len(v))
    n = max([n] + [int(k.split("[")[1][:-1]) for k in controller if k.split("[")[0] in GAINS and "[" in k])
    per = {}
    for g in GAINS:
        if g not in controller and not any(k.startswith(g + "[") for k in controller):
            raise KeyError(f"the controller's parameters have no {g}")
        vals = _per_joint(controller.get(g, 1.0), n)
        for k, v in controller.items():
            if k.startswith(g + "[") and k.endswith("]"):
                vals[int(k[len(g) + 1 : -1]) - 1] = number(v, k)
        per[g] = vals
    return [joint_condition(*(per[g][j] for g in GAINS)) for j in range(n)]


def holds(joints: Sequence[JointCondition]) -> bool:
    return all(j.holds for j in joints)


def margin(joints: Sequence[JointCondition]) -> float:
    """The worst joint's :attr:`JointCondition.margin` (``<= 0``: (11) holds on every joint,
    but for the boundary itself, where (11)'s strict inequality fails)."""
    return max(j.margin for j in joints)
