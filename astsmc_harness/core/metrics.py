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

A robot run also records the tool frame of the true arm (the plant's ``ee_position[1..3]``,
``ee_rotation[1..9]``, row-major) and of the reference (the trajectory's ``ee_position_ref``,
``ee_rotation_ref``), the stops (``at_limit[i]``, ``limit_contacts``) and the commands; its
metrics then add, per run (:func:`ee_metrics`, :func:`stop_metrics`, :func:`saturation_metrics`):

================== ================================================================ ==========
key                definition                                                       unit
================== ================================================================ ==========
ee_rms_mm          RMS of ``‖p − p_ref‖`` over the whole run (tool origin)          mm
ee_rms_ss_mm       same over ``t >= t_ss``                                          mm
ee_max_ss_mm       ``max ‖p − p_ref‖`` over ``t >= t_ss``                           mm
ee_max_mm          ``max ‖p − p_ref‖`` over the whole run                           mm
rot_rms_deg        RMS of the angle of ``R_refᵀ R`` over the whole run              deg
rot_rms_ss_deg     same over ``t >= t_ss``                                          deg
rot_max_ss_deg     its maximum over ``t >= t_ss``                                   deg
limit_contacts     the plant's count of stop contacts at the end                    1
stops              per joint that was beyond a limit: joint, side, first time,      s
                   time beyond it (``at_limit ≠ 0``, ZOH)
sat_share          share of the run with some joint's command beyond its limit      1
sat_episodes       number of maximal intervals with some joint saturated            1
ee_rms_sat_mm      RMS of ``‖p − p_ref‖`` at the instants some joint is saturated   mm
ee_rms_unsat_mm    the same at the other instants                                   mm
recovery_s         the longest time, over the episodes, from an episode's end to    s
                   the first instant with ``‖p − p_ref‖ ≤ recovery_mm`` (default
                   1 mm); ``inf`` when an episode is never recovered from
tv_tau_total       ``Σ_j TV(τ_j)``, the torque's total variation over the joints    N·m
================== ================================================================ ==========

The orientation error is ``atan2(‖vee(E − Eᵀ)‖/2, (tr E − 1)/2)`` with ``E = R_refᵀ R``, the
angle of the rotation taking the reference tool frame to the true one (accurate near 0 and
π, where ``arccos`` of the trace is not). Instants are the communication points; RMS over a
subset of them (saturated or not) is over the samples, the grid being uniform.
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
#: Run keys of a robot run (tool frame, stops, saturation); absent for the 2-link FMUs.
EE_KEYS = ("ee_rms_mm", "ee_rms_ss_mm", "ee_max_ss_mm", "ee_max_mm", "rot_rms_deg", "rot_rms_ss_deg", "rot_max_ss_deg")
SATURATION_KEYS = ("sat_share", "sat_episodes", "ee_rms_sat_mm", "ee_rms_unsat_mm", "recovery_s", "tv_tau_total")
#: Default threshold of ``recovery_s``: the tool back within 1 mm of its reference.
RECOVERY_MM = 1.0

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
    "ee_rms_mm": ("RMS ‖e_p‖", "mm"),
    "ee_rms_ss_mm": ("RMS ‖e_p‖ (t≥t_ss)", "mm"),
    "ee_max_ss_mm": ("max‖e_p‖ (t≥t_ss)", "mm"),
    "ee_max_mm": ("max‖e_p‖", "mm"),
    "rot_rms_deg": ("RMS e_R", "deg"),
    "rot_rms_ss_deg": ("RMS e_R (t≥t_ss)", "deg"),
    "rot_max_ss_deg": ("max e_R (t≥t_ss)", "deg"),
    "limit_contacts": ("stop contacts", "-"),
    "sat_share": ("share saturated", "-"),
    "sat_episodes": ("saturation episodes", "-"),
    "ee_rms_sat_mm": ("RMS ‖e_p‖ saturated", "mm"),
    "ee_rms_unsat_mm": ("RMS ‖e_p‖ not saturated", "mm"),
    "recovery_s": ("recovery", "s"),
    "tv_tau_total": ("ΣTV(τ)", "N·m"),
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
    out = run_metrics(t, errors, taus, cmds if have_cmd else None, L=L, t_ss=t_ss)
    out |= robot_metrics(signals, n_joints, t_ss=t_ss)
    return out


def orientation_error(R: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """The angle (rad) of ``R_refᵀ R`` at each sample; ``R``, ``R_ref`` of shape (n, 3, 3)."""
    E = np.einsum("nji,njk->nik", R_ref, R)
    c = 0.5 * (E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0)
    v = np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1)
    return np.arctan2(0.5 * np.linalg.norm(v, axis=1), c)


def ee_metrics(
    t: np.ndarray, p: np.ndarray, p_ref: np.ndarray, R: np.ndarray, R_ref: np.ndarray, t_ss: float = 10.0
) -> dict[str, float]:
    """Tool-frame errors of a run (:data:`EE_KEYS`): ``p``, ``p_ref`` (n, 3) in m, ``R``,
    ``R_ref`` (n, 3, 3)."""
    t = np.asarray(t, dtype=float)
    ep = 1e3 * np.linalg.norm(np.asarray(p, dtype=float) - np.asarray(p_ref, dtype=float), axis=1)
    er = np.degrees(orientation_error(np.asarray(R, dtype=float), np.asarray(R_ref, dtype=float)))
    ss = steady_mask(t, t_ss)
    enough = np.count_nonzero(ss) >= 2
    nan = float("nan")
    return {
        "ee_rms_mm": rms(ep, t),
        "ee_rms_ss_mm": rms(ep[ss], t[ss]) if enough else nan,
        "ee_max_ss_mm": float(np.max(ep[ss])) if enough else nan,
        "ee_max_mm": float(np.max(ep)),
        "rot_rms_deg": rms(er, t),
        "rot_rms_ss_deg": rms(er[ss], t[ss]) if enough else nan,
        "rot_max_ss_deg": float(np.max(er[ss])) if enough else nan,
    }


def stop_metrics(t: np.ndarray, at_limit: Sequence[np.ndarray], contacts: np.ndarray | None) -> dict:
    """Which joints were beyond a limit, on which side, first when and for how long (ZOH)."""
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    stops = []
    for j, a in enumerate(at_limit):
        a = np.asarray(a)
        hit = np.flatnonzero(a != 0)
        if hit.size:
            k = int(hit[0])
            stops.append(
                {
                    "joint": j + 1,
                    "side": "upper" if a[k] > 0 else "lower",
                    "first_time": float(t[k]),
                    "time_beyond": float(np.sum((a[:-1] != 0) * dt)),
                }
            )
    return {"limit_contacts": int(contacts[-1]) if contacts is not None and len(contacts) else 0, "stops": stops}


def saturated_instants(taus: Sequence[np.ndarray], tau_cmds: Sequence[np.ndarray]) -> np.ndarray:
    """At each sample: is some joint's command beyond its limit (``τ_cmd ≠ τ``)?"""
    sat = np.zeros(len(taus[0]), dtype=bool)
    for tau, cmd in zip(taus, tau_cmds, strict=True):
        tau, cmd = np.asarray(tau, dtype=float), np.asarray(cmd, dtype=float)
        sat |= np.abs(cmd - tau) > _SAT_RTOL * np.maximum(1.0, np.abs(tau))
    return sat


def saturation_metrics(
    t: np.ndarray, sat: np.ndarray, ee_error_mm: np.ndarray, recovery_mm: float = RECOVERY_MM
) -> dict[str, float]:
    """Saturation and the tool's error during and outside it (:data:`SATURATION_KEYS`,
    without ``tv_tau_total``). ``sat``: some joint saturated at each sample; the command of a
    sample holds until the next (ZOH), so the share is ``Σ sat_k Δt_k / T``."""
    t = np.asarray(t, dtype=float)
    sat = np.asarray(sat, dtype=bool)
    ep = np.asarray(ee_error_mm, dtype=float)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    share = _zoh(sat.astype(float), t) / span if span > 0 else float("nan")
    # episodes: maximal runs of saturated samples; an episode ends at its first unsaturated sample
    d = np.diff(sat.astype(np.int8))
    starts = [int(k) for k in np.flatnonzero(d == 1) + 1]
    ends = [int(k) for k in np.flatnonzero(d == -1) + 1]
    if sat[0]:
        starts.insert(0, 0)
    recovery = 0.0
    for e in ends:
        back = np.flatnonzero(ep[e:] <= recovery_mm)
        recovery = max(recovery, float(t[e + back[0]] - t[e]) if back.size else math.inf)
    if len(ends) < len(starts):  # saturated until the end: never recovered within the run
        recovery = math.inf
    nan = float("nan")
    return {
        "sat_share": share,
        "sat_episodes": len(starts),
        "ee_rms_sat_mm": float(np.sqrt(np.mean(ep[sat] ** 2))) if sat.any() else nan,
        "ee_rms_unsat_mm": float(np.sqrt(np.mean(ep[~sat] ** 2))) if (~sat).any() else nan,
        "recovery_s": recovery if starts else 0.0,
    }


def robot_metrics(
    signals: Mapping[str, np.ndarray], n_joints: int, t_ss: float = 10.0, recovery_mm: float = RECOVERY_MM
) -> dict:
    """The run keys of a robot run (tool frame, stops, saturation) from its recorded signals;
    empty when the tool frame is not recorded (the 2-link FMUs)."""
    pos = [f"Plant.ee_position[{i}]" for i in range(1, 4)]
    ref = [f"Trajectory.ee_position_ref[{i}]" for i in range(1, 4)]
    rot = [f"Plant.ee_rotation[{i}]" for i in range(1, 10)]
    rot_ref = [f"Trajectory.ee_rotation_ref[{i}]" for i in range(1, 10)]
    if not all(c in signals for c in pos + ref + rot + rot_ref):
        return {}
    t = np.asarray(signals["time"], dtype=float)
    p = np.column_stack([signals[c] for c in pos])
    p_ref = np.column_stack([signals[c] for c in ref])
    R = np.column_stack([signals[c] for c in rot]).reshape(-1, 3, 3)  # row-major
    R_ref = np.column_stack([signals[c] for c in rot_ref]).reshape(-1, 3, 3)
    out: dict = ee_metrics(t, p, p_ref, R, R_ref, t_ss)
    at = [signals[f"Plant.at_limit[{j}]"] for j in range(1, n_joints + 1) if f"Plant.at_limit[{j}]" in signals]
    if len(at) == n_joints:
        out |= stop_metrics(t, at, signals.get("Plant.limit_contacts"))
    taus = [signals[f"Controller.tau[{j}]"] for j in range(1, n_joints + 1)]
    cmd_names = [f"Controller.tau_cmd[{j}]" for j in range(1, n_joints + 1)]
    if all(c in signals for c in cmd_names):
        ep = 1e3 * np.linalg.norm(p - p_ref, axis=1)
        sat = saturated_instants(taus, [signals[c] for c in cmd_names])
        out |= saturation_metrics(t, sat, ep, recovery_mm)
    out["tv_tau_total"] = float(sum(total_variation(np.asarray(x, dtype=float)) for x in taus))
    return out
