"""Figures a reader can read: units on L and ‖s‖, symlog axes that say so, chatter that hides nothing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from helpers import synthetic_run

from astsmc_harness.core.results import SimulationResult
from astsmc_harness.report import figures

REPO = Path(__file__).resolve().parents[2]


def synthetic(chatter: float, noise_s: float, seed: int) -> SimulationResult:
    """Two joints, 2 s at 1 ms: a smooth torque plus a ±chatter square wave, with s and L."""
    return synthetic_run(2, chatter, seed, settle=1e-2, q_noise=1e-4, s_noise=noise_s)


def test_a_chattering_run_gets_its_own_torque_row_and_smooth_is_on_top(tmp_path, drawn):
    runs = {"smooth": synthetic(0.01, 1e-4, 1), "mild": synthetic(0.03, 1e-4, 2), "wild": synthetic(5.0, 1e-4, 3)}
    figures.tracking_figure(runs, {}, tmp_path / "t.png")
    fig = drawn[-1]
    axes = np.array(fig.axes).reshape(4, 2)  # q, e, τ of smooth and mild, τ of wild alone
    for j in (0, 1):
        shared = {ln.get_label(): ln for ln in axes[2, j].get_lines() if not ln.get_label().startswith("_")}
        alone = {ln.get_label(): ln for ln in axes[3, j].get_lines() if not ln.get_label().startswith("_")}
        assert set(shared) == {"smooth", "mild"} and set(alone) == {"wild"}
        assert shared["smooth"].get_zorder() > shared["mild"].get_zorder()  # the smoother line on top
        assert axes[2, j].get_ylim() == axes[3, j].get_ylim()  # one scale: amplitudes compare
        assert "alone" in axes[3, j].get_title()
        assert axes[2, j].get_ylabel() == f"τ{j + 1} [N·m]"
    # without a chattering run: three rows, as before
    figures.tracking_figure({"smooth": runs["smooth"], "mild": runs["mild"]}, {}, tmp_path / "t2.png")
    assert len(drawn[-1].axes) == 6
    assert (tmp_path / "t.png").stat().st_size > 0


def test_error_axes_say_they_are_symlog_and_l_and_s_have_units(tmp_path, drawn):
    runs = {"a": synthetic(0.01, 1e-4, 1), "b": synthetic(0.01, 1e-2, 2)}
    figures.tracking_figure(runs, {}, tmp_path / "t.png")
    ax_e = drawn[-1].axes[2]
    assert ax_e.get_yscale() == "symlog"
    assert "symlog: linear for |e| < 0.001 rad" in ax_e.get_ylabel() and "[rad]" in ax_e.get_ylabel()

    figures.adaptation_figure(runs, {}, tmp_path / "a.png", sigma=0.05)
    ax_l, ax_s = drawn[-1].axes
    assert ax_l.get_ylabel() == "adaptive coefficient L [1] (dimensionless)"
    assert ax_s.get_ylabel() == "‖s‖ [rad/s] (log scale)" and ax_s.get_yscale() == "log"
    lines = {ln.get_label(): ln for ln in ax_s.get_lines()}
    assert lines["a"].get_zorder() > lines["b"].get_zorder()  # the noisy ‖s‖ behind the clean one
    assert "σ = 0.05 rad/s" in lines

    figures.noise_figure(runs, {}, tmp_path / "n.png", sigma=0.05)
    ax_e, ax_l, ax_s = drawn[-1].axes
    assert ax_e.get_yscale() == "symlog" and "symlog: linear" in ax_e.get_ylabel()
    assert "[1]" in ax_l.get_ylabel() and "[rad/s]" in ax_s.get_ylabel()


def test_run_plot_draws_the_runs_figure(tmp_path, dist):
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "astsmc_harness",
            "run",
            "5.3",
            "--run",
            "law8",
            "--stop",
            "1",
            "--plot",
            "--out",
            str(out),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        env={"ASTSMC_PROGRESS": "0", "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    # 5.3's figure of law8; the noise figure shows other runs (law8_noise, law40_noise): not drawn
    assert f"figure: {out / 'fig4_adaptation.png'}" in proc.stdout
    assert (out / "fig4_adaptation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "fig5_noise.png").exists()
