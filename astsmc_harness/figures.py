"""Figures in the spirit of the paper's Figures 2-6 (matplotlib, Agg backend, PNG).

``[[figures]]`` entries of a scenario file pick a ``kind``:

``surface``    5.1: e(t), ė(t) and |e(t)| (log) for each θ and the fast terminal surface.
``tracking``   positions vs references, errors (symlog scale), torques per joint (Fig. 3 /
               Fig. 6 layout); ``limits = true`` draws the torque limits of the first run.
``adaptation`` L(t) and ‖s‖(t) with the dead zone σ (Fig. 4).
``noise``      error of joint 1, L(t) and ‖s‖(t) under measurement noise (Fig. 5).
``sweep``      a swept parameter against the steady-state metrics, with the baseline runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
_SAVE = {"dpi": 110, "metadata": {"Software": None}}  # no version string: stable files


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, **_SAVE)
    plt.close(fig)
    return path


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
    for ax, tag in zip(axes, "abc"):
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"({tag})")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def tracking_figure(runs: Mapping[str, object], labels: Mapping[str, str], path: Path, title: str = "",
                    limits: Sequence[tuple[float, float]] | None = None) -> Path:
    """``limits``: per joint ``(tau_min, tau_max)`` to draw, or None."""
    names = list(runs)
    first = runs[names[0]]
    nj = _n_joints(first)
    fig, axes = plt.subplots(3, nj, figsize=(6.5 * nj, 9), sharex=True, squeeze=False)
    for j in range(1, nj + 1):
        ax_q, ax_e, ax_tau = axes[0, j - 1], axes[1, j - 1], axes[2, j - 1]
        t = first["time"]
        ax_q.plot(t, first[f"Trajectory.q_ref[{j}]"], "k--", lw=1.4, label="reference")
        for i, name in enumerate(names):
            r = runs[name]
            col = COLORS[i % len(COLORS)]
            e = r[f"Plant.q_true[{j}]"] - r[f"Trajectory.q_ref[{j}]"]
            ax_q.plot(r["time"], r[f"Plant.q_true[{j}]"], color=col, lw=1.0, label=labels.get(name, name))
            ax_e.plot(r["time"], e, color=col, lw=0.9, label=labels.get(name, name), zorder=2 + len(names) - i)
            # the first run (the proposed controller) is drawn on top of the others
            z = 2 + len(names) - i
            ax_tau.plot(r["time"], r[f"Controller.tau[{j}]"], color=col, lw=0.7, label=labels.get(name, name), zorder=z)
        if limits:
            lo, hi = limits[j - 1]
            ax_tau.axhline(hi, color="gray", ls=":", lw=1, label="limits")
            ax_tau.axhline(lo, color="gray", ls=":", lw=1)
        ax_q.set_ylabel(f"q{j} [rad]")
        ax_e.set_ylabel(f"e{j} = q{j} − q{j},ref [rad]")
        ax_e.set_yscale("symlog", linthresh=1e-3)
        ax_tau.set_ylabel(f"τ{j} [N·m]")
        ax_tau.set_xlabel("t [s]")
        ax_q.set_title(f"joint {j}")
        for ax in (ax_q, ax_e, ax_tau):
            ax.grid(True, alpha=0.3)
        ax_q.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def _s_norm(r) -> np.ndarray:
    nj = _n_joints(r)
    return np.sqrt(sum(r[f"Controller.s[{j}]"] ** 2 for j in range(1, nj + 1)))


def adaptation_figure(runs: Mapping[str, object], labels: Mapping[str, str], path: Path, sigma: float | None = None,
                      title: str = "") -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(13, 4))
    for i, (name, r) in enumerate(runs.items()):
        col = COLORS[i % len(COLORS)]
        axes[0].plot(r["time"], r["Controller.L"], color=col, label=labels.get(name, name))
        axes[1].semilogy(r["time"], np.maximum(_s_norm(r), 1e-16), color=col, lw=0.6, label=labels.get(name, name))
    if sigma is not None:
        axes[1].axhline(sigma, color="k", ls=":", label=f"σ = {sigma:g}")
    axes[0].set_ylabel("L")
    axes[1].set_ylabel("‖s‖ (log)")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def noise_figure(runs: Mapping[str, object], labels: Mapping[str, str], path: Path, sigma: float | None = None,
                 title: str = "") -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(16, 4))
    for i, (name, r) in enumerate(runs.items()):
        col = COLORS[i % len(COLORS)]
        e1 = r["Plant.q_true[1]"] - r["Trajectory.q_ref[1]"]
        axes[0].plot(r["time"], e1, color=col, lw=0.7, label=labels.get(name, name))
        axes[1].plot(r["time"], r["Controller.L"], color=col, label=labels.get(name, name))
        axes[2].semilogy(r["time"], np.maximum(_s_norm(r), 1e-16), color=col, lw=0.5, label=labels.get(name, name))
    if sigma is not None:
        axes[2].axhline(sigma, color="k", ls=":", label=f"σ = {sigma:g}")
    axes[0].set_ylabel("e1 [rad]")
    axes[0].set_yscale("symlog", linthresh=1e-3)
    axes[1].set_ylabel("L")
    axes[2].set_ylabel("‖s‖ (log)")
    for ax, tag in zip(axes, "abc"):
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"({tag})")
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def sweep_figure(sweep: Mapping, labels: Mapping[str, str], path: Path, metrics: Sequence[str], title: str = "") -> Path:
    from .metrics import LABELS

    values = np.array([float(v) for v in sweep["values"]])
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 4), squeeze=False)
    for ax, metric in zip(axes[0], metrics):
        k = 0
        for name, series in sweep["runs"].items():
            nj = len(series[0]["joints"])
            for j in range(nj):
                ys = [m["joints"][j][metric] for m in series]
                ax.loglog(values, ys, "o-", color=COLORS[k % len(COLORS)], label=f"{labels.get(name, name)} joint {j + 1}")
                k += 1
        for name, m in sweep["baseline"].items():
            for j, jm in enumerate(m["joints"]):
                ax.axhline(jm[metric], color=COLORS[k % len(COLORS)], ls="--" if j == 0 else ":",
                           label=f"{labels.get(name, name)} joint {j + 1}")
            k += 1
        label, unit = LABELS.get(metric, (metric, ""))
        ax.set_ylabel(f"{label} [{unit}]")
        ax.set_xlabel(sweep.get("label") or sweep["parameter"])
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return _save(fig, path)
