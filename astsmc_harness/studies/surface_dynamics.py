"""Section 5.1 (Fig. 2): the error dynamics on the sliding surface s = 0, no robot.

On ``s = 0`` the proposed surface (2)-(3) leaves the scalar ODE

    ė = -ħ1 e - ħ2 μ(e) sig^α(e),   μ(e) = 1 if |e|^(1-α) >= θ else sin(π/2 · |e|^(1-α)/θ),

and the fast terminal surface ``s = ė + c1 e + c2 e^(b1/b2)`` (b2 odd, so the real root
keeps the sign) leaves ``ė = -c1 e - c2 sig^(b1/b2)(e)``. Both are integrated with SciPy's
DOP853 at tight tolerances. The fast terminal solution reaches e = 0 in finite time and stays
there; the integration stops at that zero crossing (an event) and the rest is e = 0.

With p = b1/b2 and y = |e|^(1-p) the fast terminal ODE is linear in y, which gives the
closed form used by the tests and the report:

    y(t) = (y0 + c2/c1) exp(-(1-p) c1 t) - c2/c1,   reaching time  T = ln(1 + c1 y0/c2) / ((1-p) c1).

The proposed surface follows the same law (with c1 = ħ1, c2 = ħ2, p = α) while
|e|^(1-α) >= θ, then decays exponentially (rate ħ1 + ħ2 π/(2θ) near 0) instead of in finite time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp


def sign(x: float) -> float:
    """sign with sign(0) = 0."""
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def sig(x: float, a: float) -> float:
    """|x|^a sign(x), never a power of a negative base."""
    return abs(x) ** a * sign(x)


def mu(e: float, alpha: float, theta: float) -> float:
    """The switching function (3)."""
    p = abs(e) ** (1.0 - alpha)
    return 1.0 if p >= theta else math.sin(0.5 * math.pi * p / theta)


def proposed_rate(e: float, alpha: float, theta: float, hbar1: float, hbar2: float) -> float:
    """ė on s = 0 for the proposed surface (22)."""
    return -hbar1 * e - hbar2 * mu(e, alpha, theta) * sig(e, alpha)


def proposed_wp_dot(e: float, edot: float, alpha: float, theta: float, hbar2: float) -> float:
    """℘̇(e) of (6), the term of the equivalent control that the surface puts there."""
    if e == 0.0:
        return hbar2 * math.pi / (2.0 * theta) * edot
    a = abs(e)
    p = a ** (1.0 - alpha)
    if p >= theta:
        return alpha * hbar2 * a ** (alpha - 1.0) * edot
    arg = 0.5 * math.pi * p / theta
    return (
        alpha * hbar2 * math.sin(arg) * a ** (alpha - 1.0) * edot
        + math.cos(arg) * hbar2 * math.pi * (1.0 - alpha) / (2.0 * theta) * edot
    )


def fast_terminal_rate(e: float, c1: float, c2: float, p: float) -> float:
    """ė on s = 0 for the fast terminal surface, p = b1/b2."""
    return -c1 * e - c2 * sig(e, p)


def fast_terminal_wp_dot(e: float, edot: float, c2: float, p: float) -> float:
    """d/dt (c2 sig^p(e)) = c2 p |e|^(p-1) ė: unbounded as e → 0 for p < 1 (the singularity)."""
    if e == 0.0:
        return math.inf if edot != 0.0 else math.nan
    return c2 * p * abs(e) ** (p - 1.0) * edot


def fast_terminal_closed_form(t: np.ndarray, e0: float, c1: float, c2: float, p: float) -> np.ndarray:
    """Exact fast terminal solution on s = 0 (see the module docstring)."""
    y0 = abs(e0) ** (1.0 - p)
    y = (y0 + c2 / c1) * np.exp(-(1.0 - p) * c1 * np.asarray(t, dtype=float)) - c2 / c1
    return sign(e0) * np.maximum(y, 0.0) ** (1.0 / (1.0 - p))


def fast_terminal_reaching_time(e0: float, c1: float, c2: float, p: float) -> float:
    y0 = abs(e0) ** (1.0 - p)
    return math.log(1.0 + c1 * y0 / c2) / ((1.0 - p) * c1)


def proposed_switch_time(e0: float, alpha: float, theta: float, hbar1: float, hbar2: float) -> float:
    """Time at which |e|^(1-α) falls to θ (the proposed law equals the terminal one before)."""
    y0 = abs(e0) ** (1.0 - alpha)
    if y0 <= theta:
        return 0.0
    return math.log((y0 + hbar2 / hbar1) / (theta + hbar2 / hbar1)) / ((1.0 - alpha) * hbar1)


@dataclass
class Curve:
    label: str
    theta: float | None  # None for the fast terminal surface
    e: np.ndarray
    edot: np.ndarray
    wp_dot: np.ndarray
    metrics: dict = field(default_factory=dict)


@dataclass
class SurfaceResult:
    t: np.ndarray
    curves: list[Curve]
    params: dict

    def to_columns(self) -> dict[str, np.ndarray]:
        cols = {"time": self.t}
        for c in self.curves:
            cols[f"{c.label}.e"] = c.e
            cols[f"{c.label}.edot"] = c.edot
        return cols


def _integrate(rate, e0: float, t: np.ndarray, stop_at_zero: bool, rtol: float, atol: float) -> np.ndarray:
    def rhs(_t, y):
        return [rate(y[0])]

    events = None
    if stop_at_zero:

        def crossing(_t, y):
            return y[0]

        crossing.terminal = True  # type: ignore[attr-defined]  # solve_ivp reads the event function's attribute
        events = [crossing]
    sol = solve_ivp(
        rhs,
        (float(t[0]), float(t[-1])),
        [e0],
        method="DOP853",
        dense_output=True,
        rtol=rtol,
        atol=atol,
        events=events,
    )
    if not sol.success:
        raise RuntimeError(f"surface integration failed: {sol.message}")
    e = np.zeros_like(t)
    t_end = float(sol.t[-1])
    inside = t <= t_end
    e[inside] = sol.sol(t[inside])[0]
    if stop_at_zero and sol.t_events[0].size:
        e[~inside] = 0.0  # reached the surface's equilibrium in finite time; stays there
        e[t >= sol.t_events[0][0]] = 0.0
    return e


def _first_time_below(t: np.ndarray, e: np.ndarray, threshold: float) -> float:
    idx = np.nonzero(np.abs(e) <= threshold)[0]
    return float(t[idx[0]]) if idx.size else float("nan")


REACH_THRESHOLDS = (1e-2, 1e-3, 1e-6)


def simulate_surfaces(
    e0: float = 2.0,
    alpha: float = 1.0 / 3.0,
    thetas=(1.0, 0.5, 0.1, 0.01),
    hbar1: float = 1.0,
    hbar2: float = 1.0,
    c1: float = 1.0,
    c2: float = 1.0,
    b1: float = 1.0,
    b2: float = 3.0,
    stop: float = 5.0,
    dt: float = 1e-3,
    rtol: float = 1e-11,
    atol: float = 1e-14,
) -> SurfaceResult:
    """Integrate both surfaces on a common output grid; compute per-curve metrics."""
    n = int(round(stop / dt))
    t = np.linspace(0.0, n * dt, n + 1)
    p = b1 / b2
    curves: list[Curve] = []

    e_ft = _integrate(lambda e: fast_terminal_rate(e, c1, c2, p), e0, t, True, rtol, atol)
    ft_edot = np.array([fast_terminal_rate(x, c1, c2, p) for x in e_ft])
    with np.errstate(divide="ignore", invalid="ignore"):
        ft_wp = np.array(
            [fast_terminal_wp_dot(x, v, c2, p) if x != 0 else np.nan for x, v in zip(e_ft, ft_edot, strict=True)]
        )
    ft = Curve("fast_terminal", None, e_ft, ft_edot, ft_wp)
    for theta in thetas:
        e = _integrate(lambda x, th=theta: proposed_rate(x, alpha, th, hbar1, hbar2), e0, t, False, rtol, atol)
        edot = np.array([proposed_rate(x, alpha, theta, hbar1, hbar2) for x in e])
        wp = np.array([proposed_wp_dot(x, v, alpha, theta, hbar2) for x, v in zip(e, edot, strict=True)])
        curves.append(Curve(f"theta={theta:g}", float(theta), e, edot, wp))
    curves.append(ft)

    closed = fast_terminal_closed_form(t, e0, c1, c2, p)
    for c in curves:
        m = {f"t_reach_{thr:g}": _first_time_below(t, c.e, thr) for thr in REACH_THRESHOLDS}
        m["e_final"] = float(c.e[-1])
        m["max_abs_edot"] = float(np.max(np.abs(c.edot)))
        finite = np.isfinite(c.wp_dot)
        m["max_abs_wp_dot"] = float(np.max(np.abs(c.wp_dot[finite]))) if finite.any() else float("nan")
        m["max_diff_e_vs_ft"] = float(np.max(np.abs(c.e - e_ft)))
        m["max_diff_edot_vs_ft"] = float(np.max(np.abs(c.edot - ft_edot)))
        if c.theta is not None:
            m["t_switch"] = proposed_switch_time(e0, alpha, c.theta, hbar1, hbar2)
        c.metrics = m
    ft.metrics["t_reach_exact"] = fast_terminal_reaching_time(e0, c1, c2, p)
    ft.metrics["max_err_vs_closed_form"] = float(np.max(np.abs(e_ft - closed)))
    # |℘̇| of the terminal surface along its own trajectory: c2 p (c1|e|^p + c2|e|^(2p-1)),
    # evaluated at small |e| to show the growth (for p < 1/2 the exponent 2p-1 is negative).
    ft.metrics["wp_dot_at"] = {f"{x:g}": c2 * p * (c1 * x**p + c2 * x ** (2 * p - 1)) for x in (1e-3, 1e-6, 1e-9)}
    params = dict(
        e0=e0, alpha=alpha, thetas=list(thetas), hbar1=hbar1, hbar2=hbar2, c1=c1, c2=c2, b1=b1, b2=b2, stop=stop, dt=dt
    )
    return SurfaceResult(t, curves, params)
