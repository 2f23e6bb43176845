"""Performance metrics of a closed-loop run, per joint.

Conventions (they matter for the numbers; the report repeats them):

* The tracking error is ``e = q_true - q_ref`` (the plant's noise-free position), so that
  measurement noise counts as what it does to the arm, not as error by itself.
* Signals that vary continuously (e) are integrated with the trapezoidal rule.
* The torque is held constant over each communication step (zero-order hold), so integrals
  of τ are exact left-rectangle sums ``Σ f(τ_k) (t_{k+1} - t_k)`` over the steps.
* "Steady state" means ``t >= t_ss`` (default 10 s, half of the paper's 20 s run).

Metric keys (per joint ``j``; units for a revolute joint):

============== ==================================================================== ==========
key            definition                                                           unit
============== ==================================================================== ==========
rms_e          ``sqrt(∫ e² dt / T)`` over the whole run                             rad
rms_e_ss       same over ``t >= t_ss``                                              rad
max_abs_e_ss   ``max |e|`` over ``t >= t_ss``                                       rad
iae            ``∫ |e| dt``                                                         rad·s
itae           ``∫ t |e| dt``                                                       rad·s²
tau_sq         ``∫ τ² dt`` (ZOH); the sum over joints is ``∫ ‖τ‖² dt``              N²m²s
rms_tau        ``sqrt(∫ τ² dt / T)``, the torque's magnitude                        N·m
tv_tau         total variation ``Σ |τ_{k+1} - τ_k|`` (chattering index)             N·m
sat_time       time with the command outside the limits, ``τ_cmd ≠ τ`` (ZOH)        s
peak_tau       ``max |τ|``                                                          N·m
============== ==================================================================== ==========

And per run (not per joint): ``L_final``, ``L_peak`` (adaptive coefficient; ``None`` for a
controller without one) and ``tau_sq_total`` = ``∫ ‖τ‖² dt``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

PER_JOINT_KEYS = (
    "rms_e",
    "rms_e_ss",
    "max_abs_e_ss",
    "iae",
    "itae",
    "tau_sq",
    "rms_tau",
    "tv_tau",
    "sat_time",
    "peak_tau",
)
RUN_KEYS = ("L_final", "L_peak", "tau_sq_total")

#: Human-readable label and unit of each metric, for tables.
LABELS = {
    "rms_e": ("RMS e", "rad"),
    "rms_e_ss": ("RMS e (t≥t_ss)", "rad"),
    "max_abs_e_ss": ("max|e| (t≥t_ss)", "rad"),
    "iae": ("IAE", "rad·s"),
    "itae": ("ITAE", "rad·s²"),
    "tau_sq": ("∫τ²dt", "N²m²s"),
    "rms_tau": ("RMS τ", "N·m"),
    "tv_tau": ("TV(τ)", "N·m"),
    "sat_time": ("t_sat", "s"),
    "peak_tau": ("peak|τ|", "N·m"),
    "L_final": ("L(T)", "-"),
    "L_peak": ("max L", "-"),
    "tau_sq_total": ("∫‖τ‖²dt", "N²m²s"),
}

# Relative tolerance below which τ_cmd and τ count as equal (the limits clamp exactly, so
# any real saturation differs by far more than rounding).
_SAT_RTOL = 1e-12


def _trapz(y: np.ndarray, t: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _zoh(y: np.ndarray, t: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.sum(y[:-1] * np.diff(t)))


def steady_mask(t: np.ndarray, t_ss: float) -> np.ndarray:
    # A hair of slack so that a grid point computed as 9.999999999998 counts as 10 s.
    return t >= t_ss - 1e-9 * max(1.0, abs(t_ss))


def rms(y: np.ndarray, t: np.ndarray) -> float:
    """Root mean square of a continuous signal sampled at ``t`` (trapezoidal)."""
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    if span <= 0:
        return float(abs(y[0])) if len(y) else float("nan")
    return math.sqrt(_trapz(y * y, t) / span)


def total_variation(y: np.ndarray) -> float:
    return float(np.sum(np.abs(np.diff(y)))) if len(y) > 1 else 0.0


def joint_metrics(
    t: np.ndarray,
    e: np.ndarray,
    tau: np.ndarray,
    tau_cmd: np.ndarray | None = None,
    t_ss: float = 10.0,
) -> dict[str, float]:
    """Metrics of one joint. ``tau_cmd`` (the unsaturated command) enables ``sat_time``."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if not (len(t) == len(e) == len(tau)):
        raise ValueError("t, e and tau must have the same length")
    ss = steady_mask(t, t_ss)
    out: dict[str, float] = {}
    out["rms_e"] = rms(e, t)
    if np.count_nonzero(ss) >= 2:
        out["rms_e_ss"] = rms(e[ss], t[ss])
        out["max_abs_e_ss"] = float(np.max(np.abs(e[ss])))
    else:
        out["rms_e_ss"] = float("nan")
        out["max_abs_e_ss"] = float("nan")
    out["iae"] = _trapz(np.abs(e), t)
    out["itae"] = _trapz(t * np.abs(e), t)
    out["tau_sq"] = _zoh(tau * tau, t)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    out["rms_tau"] = math.sqrt(out["tau_sq"] / span) if span > 0 else float("nan")
    out["tv_tau"] = total_variation(tau)
    if tau_cmd is not None:
        tau_cmd = np.asarray(tau_cmd, dtype=float)
        sat = np.abs(tau_cmd - tau) > _SAT_RTOL * np.maximum(1.0, np.abs(tau))
        out["sat_time"] = _zoh(sat.astype(float), t)
    else:
        out["sat_time"] = float("nan")
    out["peak_tau"] = float(np.max(np.abs(tau))) if len(tau) else float("nan")
    return out


def run_metrics(
    t: np.ndarray,
    errors: Sequence[np.ndarray],
    taus: Sequence[np.ndarray],
    tau_cmds: Sequence[np.ndarray] | None = None,
    L: np.ndarray | None = None,
    t_ss: float = 10.0,
) -> dict:
    """Metrics of a run: ``{"joints": [{...joint 1...}, ...], "L_final": .., ...}``."""
    joints = []
    for j, (e, tau) in enumerate(zip(errors, taus, strict=True)):
        cmd = tau_cmds[j] if tau_cmds is not None else None
        joints.append(joint_metrics(t, e, tau, cmd, t_ss=t_ss))
    out: dict = {"t_ss": t_ss, "joints": joints}
    if L is not None:
        L = np.asarray(L, dtype=float)
        out["L_final"] = float(L[-1])
        out["L_peak"] = float(np.max(L))
    else:
        out["L_final"] = None
        out["L_peak"] = None
    out["tau_sq_total"] = float(sum(j["tau_sq"] for j in joints))
    return out


def metrics_from_signals(signals: Mapping[str, np.ndarray], n_joints: int, uses_L: bool, t_ss: float = 10.0) -> dict:
    """Metrics from recorded signals named like the CSV columns (``Plant.q_true[1]``, ...)."""
    t = signals["time"]
    errors, taus, cmds = [], [], []
    have_cmd = all(f"Controller.tau_cmd[{j}]" in signals for j in range(1, n_joints + 1))
    for j in range(1, n_joints + 1):
        q = signals.get(f"Plant.q_true[{j}]")
        if q is None:  # an FMU without the noise-free output: fall back to the measurement
            q = signals[f"Plant.q[{j}]"]
        errors.append(q - signals[f"Trajectory.q_ref[{j}]"])
        taus.append(signals[f"Controller.tau[{j}]"])
        if have_cmd:
            cmds.append(signals[f"Controller.tau_cmd[{j}]"])
    L = signals.get("Controller.L") if uses_L else None
    return run_metrics(t, errors, taus, cmds if have_cmd else None, L=L, t_ss=t_ss)
