"""Figures in the spirit of the paper's Figures 2-6 (matplotlib, Agg backend, PNG).

``[[figures]]`` entries of a scenario file pick a ``kind``:

``surface``    5.1: e(t), ė(t) and |e(t)| (log) for each θ and the fast terminal surface.
``tracking``   positions vs references, errors (symlog scale, linear below 1e-3 rad, said on
               the axis), torques per joint (Fig. 3 / Fig. 6 layout), the smoothest torque on
               top; a run whose torque varies 5× more than the smoothest run's gets a torque
               row of its own (same scale); ``limits = true`` draws the torque limits of the first run.
``adaptation`` L(t) and ‖s‖(t) with the dead zone σ (Fig. 4).
``noise``      error of joint 1, L(t) and ‖s‖(t) under measurement noise (Fig. 5).
``sweep``      a swept parameter against the steady-state metrics, with the baseline runs.
``joints``     small multiples for N joints (the robot scenarios): one row per joint, its
               tracking error (symlog, mrad) beside its torque, one shared time axis, one
               legend for the whole figure, the torque limits dotted (``limits = true``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core import plot_style  # noqa: E402
from ..core.plot_style import COLORS  # noqa: E402

if TYPE_CHECKING:
    from ..core.results import SimulationResult

    #: The runs of a figure by name, and the legend's label of a run where it is not its name.
    Runs = Mapping[str, SimulationResult]
    Labels = Mapping[str, str]


def _n_joints(res) -> int:
    j = 0
    while f"Controller.tau[{j + 1}]" in res:
        j += 1
    return j


def surface_figure(result, path: Path, title: str = "5.1: convergence on the sliding surface") -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    t = result.t
    for i, c in enumerate(result.curves):
        style = dict(color="k", ls="--", lw=1.6) if c.theta is None else dict(color=COLORS[i % len(COLORS)], lw=1.2)
        label = "fast terminal SMS" if c.theta is None else f"proposed, θ = {c.theta:g}"
        axes[0].plot(t, c.e, label=label, **style)
        axes[1].plot(t, c.edot, label=label, **style)
        pos = np.abs(c.e) > 0
        axes[2].semilogy(t[pos], np.abs(c.e[pos]), label=label, **style)
    axes[0].set_ylabel("e")
    axes[1].set_ylabel("ė")
    axes[2].set_ylabel("|e| (log)")
    axes[2].set_ylim(1e-12, 10)
    for ax, tag in zip(axes, "abc", strict=True):
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"({tag})")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return plot_style.save_png(fig, path)


#: Linear range of the symmetric-log error axes [rad]: errors below it are drawn linearly.
ERROR_LINTHRESH = 1e-3
#: A run whose torque varies this many times more than the smoothest run's (total variation)
#: gets a torque panel of its own: drawn with the others, its band would hide them.
OWN_PANEL_RATIO = 5.0


def _symlog_error_axis(ax, label: str, linthresh: float = ERROR_LINTHRESH) -> None:
    """A symmetric-log error axis that says so: the label names the scale and its linear
    band, which is shaded."""
    ax.set_yscale("symlog", linthresh=linthresh)
    ax.axhspan(-linthresh, linthresh, color="0.5", alpha=0.08, lw=0, zorder=0)
    ax.set_ylabel(f"{label}\nsymlog: linear for |e| < {linthresh:g} rad", fontsize=9)


def total_variation(x: np.ndarray) -> float:
    return float(np.sum(np.abs(np.diff(np.asarray(x, dtype=float)))))


def _smooth_on_top(tvs: Sequence[float]) -> list[int]:
    """zorders: the signal that varies least on top, the most chattering one at the back."""
    rank = np.argsort(np.argsort(-np.asarray(tvs, dtype=float), kind="stable"), kind="stable")
    return [3 + int(r) for r in rank]


def own_panel_runs(tvs: Mapping[str, float], ratio: float = OWN_PANEL_RATIO) -> list[str]:
    """The runs that get a torque panel each: those whose total variation exceeds the
    smoothest run's ``ratio`` times (the caller sums it over the joints)."""
    if len(tvs) < 2:
        return []
    least = min(tvs.values())
    return [n for n, v in tvs.items() if v > ratio * least]


def tracking_figure(
    runs: Runs, labels: Labels, path: Path, title: str = "", limits: Sequence[tuple[float, float]] | None = None
) -> Path:
    """Positions, errors (symlog) and torques per joint. ``limits``: per joint ``(tau_min,
    tau_max)`` to draw, or None.

    Torques are drawn smoothest on top (least total variation), and a run that chatters
    :data:`OWN_PANEL_RATIO` times more than every other gets a torque row of its own, on the
    same time axis, so that its band does not hide the others."""
    names = list(runs)
    first = runs[names[0]]
    nj = _n_joints(first)
    tv = {n: [total_variation(runs[n][f"Controller.tau[{j}]"]) for j in range(1, nj + 1)] for n in names}
    apart = own_panel_runs({n: sum(v) for n, v in tv.items()})
    shared = [n for n in names if n not in apart]
    rows = 3 + len(apart)
    fig, axes = plt.subplots(rows, nj, figsize=(6.5 * nj, 9 if rows == 3 else 2.5 * rows), sharex=True, squeeze=False)
    for j in range(1, nj + 1):
        ax_q, ax_e = axes[0, j - 1], axes[1, j - 1]
        tau_axes = {n: axes[2, j - 1] for n in shared} | {n: axes[3 + k, j - 1] for k, n in enumerate(apart)}
        t = first["time"]
        ax_q.plot(t, first[f"Trajectory.q_ref[{j}]"], "k--", lw=1.4, label="reference", zorder=10)
        errors = {n: runs[n][f"Plant.q_true[{j}]"] - runs[n][f"Trajectory.q_ref[{j}]"] for n in names}
        z_e = dict(zip(names, _smooth_on_top([total_variation(errors[n]) for n in names]), strict=True))
        z_tau = dict(zip(names, _smooth_on_top([tv[n][j - 1] for n in names]), strict=True))
        for i, name in enumerate(names):
            r = runs[name]
            col = COLORS[i % len(COLORS)]
            lab = labels.get(name, name)
            ax_q.plot(r["time"], r[f"Plant.q_true[{j}]"], color=col, lw=1.0, label=lab)
            ax_e.plot(r["time"], errors[name], color=col, lw=0.9, label=lab, zorder=z_e[name])
            tau_axes[name].plot(r["time"], r[f"Controller.tau[{j}]"], color=col, lw=0.7, label=lab, zorder=z_tau[name])
        torque_rows = [axes[k, j - 1] for k in range(2, rows)]
        lo_all = min(float(np.min(runs[n][f"Controller.tau[{j}]"])) for n in names)
        hi_all = max(float(np.max(runs[n][f"Controller.tau[{j}]"])) for n in names)
        pad = 0.05 * (hi_all - lo_all or 1.0)
        for ax in torque_rows:
            if limits:
                lo, hi = limits[j - 1]
                ax.axhline(hi, color="gray", ls=":", lw=1, label="limits")
                ax.axhline(lo, color="gray", ls=":", lw=1)
            ax.set_ylabel(f"τ{j} [N·m]")
            if apart:  # one scale in every torque row of the joint: amplitudes compare
                ax.set_ylim(lo_all - pad, hi_all + pad)
                ax.legend(fontsize=8, loc="upper right")
        if apart:
            base = min(tv[n][j - 1] for n in shared)
            for k, n in enumerate(apart):
                axes[3 + k, j - 1].set_title(
                    f"τ{j} of {labels.get(n, n)} alone: it varies {tv[n][j - 1] / base:.0f}× "
                    f"more than {labels.get(shared[0], shared[0])}'s"
                    if len(shared) == 1
                    else f"τ{j} of {labels.get(n, n)} alone (it chatters)",
                    fontsize=9,
                )
        ax_q.set_ylabel(f"q{j} [rad]")
        _symlog_error_axis(ax_e, f"e{j} = q{j} − q{j},ref [rad]")
        axes[rows - 1, j - 1].set_xlabel("t [s]")
        ax_q.set_title(f"joint {j}")
        for ax in axes[:, j - 1]:
            ax.grid(True, alpha=0.3)
        ax_q.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return plot_style.save_png(fig, path)


#: Linear range of the symmetric-log error axes of :func:`joints_figure` [mrad].
JOINT_ERROR_LINTHRESH_MRAD = 1.0
#: The tool's position error (mm) and orientation error (deg) are drawn linear below these.
EE_ERROR_LINTHRESH_MM = 0.1
EE_ROT_LINTHRESH_DEG = 0.01


def tool_errors(res) -> tuple[np.ndarray, np.ndarray] | None:
    """The tool's position error ``‖p − p_ref‖`` (mm) and orientation error (deg, the angle of
    ``R_refᵀ R``) of a recorded run; ``None`` without the tool frame's columns."""
    from ..core.metrics import orientation_error

    cols = [f"Plant.ee_position[{i}]" for i in (1, 2, 3)] + [f"Trajectory.ee_position_ref[{i}]" for i in (1, 2, 3)]
    cols += [f"Plant.ee_rotation[{i}]" for i in range(1, 10)] + [
        f"Trajectory.ee_rotation_ref[{i}]" for i in range(1, 10)
    ]
    if not all(c in res for c in cols):
        return None
    p = np.column_stack([res[f"Plant.ee_position[{i}]"] for i in (1, 2, 3)])
    p_ref = np.column_stack([res[f"Trajectory.ee_position_ref[{i}]"] for i in (1, 2, 3)])
    R = np.column_stack([res[f"Plant.ee_rotation[{i}]"] for i in range(1, 10)]).reshape(-1, 3, 3)
    R_ref = np.column_stack([res[f"Trajectory.ee_rotation_ref[{i}]"] for i in range(1, 10)]).reshape(-1, 3, 3)
    return 1e3 * np.linalg.norm(p - p_ref, axis=1), np.degrees(orientation_error(R, R_ref))


def joints_figure(
    runs: Runs, labels: Labels, path: Path, title: str = "", limits: Sequence[tuple[float, float]] | None = None
) -> Path:
    """Small multiples for N joints: row ``j`` holds joint j's tracking error ``e_j = q_true,j −
    q_ref,j`` (mrad, symmetric-log, linear below :data:`JOINT_ERROR_LINTHRESH_MRAD`) and its
    applied torque ``τ_j`` (N·m, the limits dotted when given). Every panel shares the time
    axis (labelled once, at the bottom); one legend, above the panels, names the runs. Of
    overlapping signals the one that varies least is drawn on top (total variation), so a
    chattering torque does not hide the others."""
    names = list(runs)
    first = runs[names[0]]
    nj = _n_joints(first)
    same = identical_runs(runs, nj)
    tool = {n: tool_errors(runs[n]) for n in names}
    has_tool = all(v is not None for v in tool.values())
    top = 2 if has_tool else 1  # the legend, then the tool's row when recorded
    fig = plt.figure(figsize=(13, 1.55 * (nj + top - 1) + 1.6))
    grid = fig.add_gridspec(nj + top, 2, height_ratios=[0.32] + [1.0] * (nj + top - 1))
    ax_legend = fig.add_subplot(grid[0, :])
    ax_legend.axis("off")
    axes = np.empty((nj, 2), dtype=object)
    for j in range(nj):
        for k in range(2):
            share = axes[0, 0] if j or k else None
            axes[j, k] = fig.add_subplot(grid[j + top, k], sharex=share)
    if has_tool:
        ax_p = fig.add_subplot(grid[1, 0], sharex=axes[0, 0])
        ax_r = fig.add_subplot(grid[1, 1], sharex=axes[0, 0])
        _tool_panels(ax_p, ax_r, {n: v for n, v in tool.items() if v is not None}, runs, labels, same)
    handles = []
    lin = JOINT_ERROR_LINTHRESH_MRAD
    for j in range(1, nj + 1):
        ax_e, ax_tau = axes[j - 1]
        errors = {n: 1e3 * (runs[n][f"Plant.q_true[{j}]"] - runs[n][f"Trajectory.q_ref[{j}]"]) for n in names}
        torques = {n: runs[n][f"Controller.tau[{j}]"] for n in names}
        z_e = dict(zip(names, _smooth_on_top([total_variation(errors[n]) for n in names]), strict=True))
        z_tau = dict(zip(names, _smooth_on_top([total_variation(torques[n]) for n in names]), strict=True))
        for i, name in enumerate(names):
            col = COLORS[i % len(COLORS)]
            lab = labels.get(name, name)
            style: dict = {"color": col, "label": lab}
            if name in same:  # bit-identical to an earlier run: dashed over it, so both show
                style |= {"ls": (0, (4, 4)), "label": f"{lab} (identical to {labels.get(same[name], same[name])})"}
                z = {"zorder": 30}
            t = runs[name]["time"]
            (line,) = ax_e.plot(t, errors[name], lw=0.8, **style, **(z if name in same else {"zorder": z_e[name]}))
            ax_tau.plot(t, torques[name], lw=0.6, **style, **(z if name in same else {"zorder": z_tau[name]}))
            if j == 1:
                handles.append(line)
        ax_e.set_yscale("symlog", linthresh=lin)
        ax_e.set_yticks(_symlog_ticks(max(float(np.max(np.abs(e))) for e in errors.values()), lin))
        ax_e.axhspan(-lin, lin, color="0.5", alpha=0.08, lw=0, zorder=0)
        ax_e.set_ylabel(f"e{j} [mrad]", fontsize=8)
        ax_tau.set_ylabel(f"τ{j} [N·m]", fontsize=8)
        if limits:
            lo, hi = limits[j - 1]
            for v in (lo, hi):
                if np.isfinite(v):
                    (lim_line,) = ax_tau.plot(
                        [t[0], t[-1]], [v, v], color="gray", ls=":", lw=1.0, label="torque limits", zorder=20
                    )
            if j == 1 and np.isfinite(hi):
                handles.append(lim_line)
        for ax in (ax_e, ax_tau):
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
            if j < nj:
                ax.tick_params(labelbottom=False)
            else:
                ax.set_xlabel("t [s]")
    axes[0, 0].set_title(
        f"tracking error e = q_true − q_ref [mrad], symlog: linear for |e| < {lin:g} mrad (shaded)", fontsize=10
    )  # (the joints' titles stay on their first row: the tests and readers find them there)
    axes[0, 1].set_title("applied torque τ (after the limits), per joint", fontsize=10)
    ax_legend.legend(handles=handles, loc="center", ncol=len(handles), fontsize=9, frameon=False)
    if title:
        fig.suptitle(title)
    return plot_style.save_png(fig, path)


def _tool_panels(
    ax_p, ax_r, tool: Mapping[str, tuple[np.ndarray, np.ndarray]], runs: Runs, labels: Labels, same
) -> None:
    """The tool's row of :func:`joints_figure`: position error (mm) and orientation error
    (deg), symmetric-log above small linear bands, the smoothest run on top."""
    names = list(tool)
    for ax, k, lin, what in (
        (ax_p, 0, EE_ERROR_LINTHRESH_MM, "‖p − p_ref‖ [mm]"),
        (ax_r, 1, EE_ROT_LINTHRESH_DEG, "e_R [deg]"),
    ):
        z = dict(zip(names, _smooth_on_top([total_variation(tool[n][k]) for n in names]), strict=True))
        for i, name in enumerate(names):
            style: dict = {"color": COLORS[i % len(COLORS)], "zorder": z[name]}
            if name in same:
                style |= {"ls": (0, (4, 4)), "zorder": 30}
            ax.plot(runs[name]["time"], tool[name][k], lw=0.8, **style)
        ax.set_yscale("symlog", linthresh=lin)
        ax.set_yticks([y for y in _symlog_ticks(max(float(np.max(tool[n][k])) for n in names), lin) if y >= 0])
        ax.set_ylim(bottom=0.0)
        ax.axhspan(0.0, lin, color="0.5", alpha=0.08, lw=0, zorder=0)
        ax.set_ylabel(what, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8, labelbottom=False)
    ax_p.set_title(
        f"tool position error ‖p − p_ref‖ [mm], symlog: linear below {EE_ERROR_LINTHRESH_MM:g} mm (shaded)", fontsize=10
    )
    ax_r.set_title(
        f"tool orientation error: angle of R_refᵀ R [deg], linear below {EE_ROT_LINTHRESH_DEG:g} deg", fontsize=10
    )


def identical_runs(runs: Runs, n_joints: int) -> dict[str, str]:
    """Run -> the earlier run whose positions and torques it repeats bit for bit (e.g.
    ASTSMCSC when nothing saturates: its compensation then never acts)."""
    names = list(runs)
    cols = [f"{c}[{j}]" for j in range(1, n_joints + 1) for c in ("Plant.q_true", "Controller.tau")]
    out: dict[str, str] = {}
    for i, name in enumerate(names):
        for other in names[:i]:
            if other not in out and all(np.array_equal(runs[name][c], runs[other][c]) for c in cols):
                out[name] = other
                break
    return out


def _symlog_ticks(peak: float, linthresh: float) -> list[float]:
    """At most seven ticks of a symmetric-log axis: 0 and ± powers of ten from the linear
    threshold up to the data's peak, thinned to every second or third decade when many."""
    top = max(0, int(np.ceil(np.log10(max(peak, linthresh) / linthresh))))
    every = max(1, int(np.ceil((top + 1) / 3)))
    ups = [linthresh * 10.0**k for k in range(0, top + 1, every)]
    return sorted([-u for u in ups] + [0.0] + ups)


def _s_norm(r) -> np.ndarray:
    nj = _n_joints(r)
    return np.sqrt(sum(r[f"Controller.s[{j}]"] ** 2 for j in range(1, nj + 1)))


L_LABEL = "adaptive coefficient L [1] (dimensionless)"
S_LABEL = "‖s‖ [rad/s] (log scale)"


def _log_s(r) -> np.ndarray:
    return np.maximum(_s_norm(r), 1e-16)


def _s_zorders(runs: Runs) -> dict[str, int]:
    """The noisiest ‖s‖ (total variation of log ‖s‖) at the back."""
    names = list(runs)
    return dict(zip(names, _smooth_on_top([total_variation(np.log10(_log_s(runs[n]))) for n in names]), strict=True))


def adaptation_figure(
    runs: Runs, labels: Labels, path: Path, sigma: float | None = None, title: str = "", error: bool = False
) -> Path:
    """L and ‖s‖ of the runs (σ dotted when given); with ``error``, the error e1 before them
    and the panels tagged (a), (b), (c) (the noise figure)."""
    if not error:
        fig, axes = plt.subplots(1, 2, figsize=(13, 4))
        _plot_l_and_s(runs, labels, axes[0], axes[1], sigma, s_lw=0.6)
        return _finish_over_time(fig, axes, title, path)
    fig, axes = plt.subplots(1, 3, figsize=(16, 4))
    names = list(runs)
    e1 = {n: runs[n]["Plant.q_true[1]"] - runs[n]["Trajectory.q_ref[1]"] for n in names}
    z_e = dict(zip(names, _smooth_on_top([total_variation(e1[n]) for n in names]), strict=True))
    for i, (name, r) in enumerate(runs.items()):
        col = COLORS[i % len(COLORS)]
        axes[0].plot(r["time"], e1[name], color=col, lw=0.7, label=labels.get(name, name), zorder=z_e[name])
    _symlog_error_axis(axes[0], "e1 = q1 − q1,ref [rad]")
    _plot_l_and_s(runs, labels, axes[1], axes[2], sigma, s_lw=0.5)
    return _finish_over_time(fig, axes, title, path, tags="abc")


def noise_figure(runs: Runs, labels: Labels, path: Path, **kwargs: Any) -> Path:
    """:func:`adaptation_figure` with the error e1 (``sigma``, ``title`` as there)."""
    return adaptation_figure(runs, labels, path, error=True, **kwargs)


def _plot_l_and_s(runs: Runs, labels: Labels, ax_l, ax_s, sigma, s_lw: float):
    """L and ‖s‖ of every run on ``ax_l`` and ``ax_s`` (the noisiest ‖s‖ at the back), with σ
    dotted on the ‖s‖ axis when given."""
    z = _s_zorders(runs)
    for i, (name, r) in enumerate(runs.items()):
        col = COLORS[i % len(COLORS)]
        ax_l.plot(r["time"], r["Controller.L"], color=col, label=labels.get(name, name))
        ax_s.semilogy(r["time"], _log_s(r), color=col, lw=s_lw, label=labels.get(name, name), zorder=z[name])
    if sigma is not None:
        ax_s.axhline(sigma, color="k", ls=":", label=f"σ = {sigma:g} rad/s", zorder=20)
    ax_l.set_ylabel(L_LABEL)
    ax_s.set_ylabel(S_LABEL)


def _finish_over_time(fig, axes, title: str, path: Path, tags: str | None = None) -> Path:
    """Axes over time, gridded, each with its legend (and its tag ``(a)``, ``(b)``, ... when
    ``tags`` are given), the figure's title, saved."""
    for k, ax in enumerate(axes):
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        if tags is not None:
            ax.set_title(f"({tags[k]})")
    if title:
        fig.suptitle(title)
    return plot_style.save_png(fig, path)


def sweep_figure(sweep: Mapping, labels: Labels, path: Path, metrics: Sequence[str], title: str = "") -> Path:
    from ..core.metrics import LABELS

    values = np.array([float(v) for v in sweep["values"]])
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 4), squeeze=False)
    for ax, metric in zip(axes[0], metrics, strict=True):
        k = 0
        for name, series in sweep["runs"].items():
            nj = len(series[0]["joints"])
            for j in range(nj):
                ys = [m["joints"][j][metric] for m in series]
                ax.loglog(
                    values, ys, "o-", color=COLORS[k % len(COLORS)], label=f"{labels.get(name, name)} joint {j + 1}"
                )
                k += 1
        for name, m in sweep["baseline"].items():
            for j, jm in enumerate(m["joints"]):
                ax.axhline(
                    jm[metric],
                    color=COLORS[k % len(COLORS)],
                    ls="--" if j == 0 else ":",
                    label=f"{labels.get(name, name)} joint {j + 1}",
                )
            k += 1
        label, unit = LABELS.get(metric, (metric, ""))
        ax.set_ylabel(f"{label} [{unit}]")
        ax.set_xlabel(sweep.get("label") or sweep["parameter"])
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return plot_style.save_png(fig, path)
