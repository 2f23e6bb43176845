"""Metrics on synthetic signals whose values are known in closed form."""

import math

import numpy as np
import pytest

from astsmc_harness.core.metrics import joint_metrics, metrics_from_signals, rms, run_metrics, total_variation

T, H = 20.0, 1e-3
t = np.linspace(0.0, T, int(round(T / H)) + 1)


def test_rms_of_a_sinusoid_over_whole_periods():
    A, P = 0.3, 5.0
    e = A * np.sin(2 * np.pi * t / P)
    m = joint_metrics(t, e, np.zeros_like(t))
    assert m["rms_e"] == pytest.approx(A / math.sqrt(2), rel=1e-9)
    assert m["rms_e_ss"] == pytest.approx(A / math.sqrt(2), rel=1e-9)
    assert m["max_abs_e_ss"] == pytest.approx(A, rel=1e-6)
    # ∫|A sin(2πt/P)| dt over T = 2 A T / π
    assert m["iae"] == pytest.approx(2 * A * T / math.pi, rel=1e-6)


def test_ramp_whole_run_and_steady_state_windows():
    e = t.copy()  # e = t
    m = joint_metrics(t, e, np.zeros_like(t), t_ss=10.0)
    assert m["rms_e"] == pytest.approx(T / math.sqrt(3), rel=1e-6)
    expected_ss = math.sqrt((T**3 - 10.0**3) / 3 / (T - 10.0))
    assert m["rms_e_ss"] == pytest.approx(expected_ss, rel=1e-6)
    assert m["max_abs_e_ss"] == pytest.approx(T)
    assert m["iae"] == pytest.approx(T**2 / 2, rel=1e-12)  # trapezoid is exact on a line
    e2 = T - t  # falls from 20 to 0: max over t >= 10 is 10
    assert joint_metrics(t, e2, np.zeros_like(t))["max_abs_e_ss"] == pytest.approx(10.0)


def test_itae_of_a_constant_error():
    c = -0.2
    m = joint_metrics(t, np.full_like(t, c), np.zeros_like(t))
    assert m["itae"] == pytest.approx(abs(c) * T**2 / 2, rel=1e-12)
    assert m["iae"] == pytest.approx(abs(c) * T, rel=1e-12)


def test_torque_integrals_use_the_zero_order_hold():
    tau = np.where(np.arange(len(t)) % 2 == 0, 3.0, -3.0)  # ±3 alternating every step
    m = joint_metrics(t, np.zeros_like(t), tau)
    assert m["tau_sq"] == pytest.approx(9.0 * T, rel=1e-12)
    assert m["rms_tau"] == pytest.approx(3.0, rel=1e-12)
    assert m["tv_tau"] == pytest.approx(6.0 * (len(t) - 1))
    assert m["peak_tau"] == 3.0
    # a torque that is only non-zero on the last sample contributes nothing (held after T)
    last = np.zeros_like(t)
    last[-1] = 100.0
    assert joint_metrics(t, np.zeros_like(t), last)["tau_sq"] == 0.0


def test_total_variation_of_a_monotone_signal_is_its_range():
    assert total_variation(np.linspace(-2.0, 5.0, 101)) == pytest.approx(7.0)
    assert total_variation(np.array([0.0, 1.0, 0.0, 1.0])) == pytest.approx(3.0)


def test_saturation_time_of_a_clipped_sinusoid():
    P = 5.0
    cmd = 2.0 * np.sin(2 * np.pi * t / P)
    tau = np.clip(cmd, -1.0, 1.0)
    m = joint_metrics(t, np.zeros_like(t), tau, cmd)
    # |2 sin| > 1 on 2/3 of each period; each of the 4 boundaries per period costs <= one step
    assert abs(m["sat_time"] - 2.0 / 3.0 * T) <= 4 * (T / P) * H
    assert m["peak_tau"] == 1.0
    none = joint_metrics(t, np.zeros_like(t), tau, tau)
    assert none["sat_time"] == 0.0


def test_run_metrics_adaptive_coefficient_and_totals():
    L = 1.0 + np.sin(t) ** 2 + 0.01 * t
    taus = [np.full_like(t, 2.0), np.full_like(t, -1.0)]
    m = run_metrics(t, [np.zeros_like(t)] * 2, taus, L=L)
    assert m["L_final"] == L[-1]
    assert m["L_peak"] == pytest.approx(float(np.max(L)))
    assert m["tau_sq_total"] == pytest.approx((4.0 + 1.0) * T)
    assert run_metrics(t, [np.zeros_like(t)], [np.zeros_like(t)])["L_final"] is None


def test_metrics_from_signals_uses_the_noise_free_position():
    q_ref = 0.5 * np.cos(0.2 * np.pi * t)
    sig = {
        "time": t,
        "Trajectory.q_ref[1]": q_ref,
        "Plant.q_true[1]": q_ref + 0.01,
        "Plant.q[1]": q_ref + 0.01 + 1e-3 * np.sign(np.sin(1000 * t)),  # noisy measurement
        "Controller.tau[1]": np.ones_like(t),
        "Controller.tau_cmd[1]": np.ones_like(t),
        "Controller.L": np.full_like(t, 2.0),
    }
    m = metrics_from_signals(sig, 1, uses_L=True)
    assert m["joints"][0]["rms_e"] == pytest.approx(0.01, rel=1e-12)
    assert m["L_final"] == 2.0
    assert metrics_from_signals(sig, 1, uses_L=False)["L_final"] is None


def test_rms_needs_matching_lengths():
    with pytest.raises(ValueError):
        joint_metrics(t, t[:-1], t)
    assert rms(np.array([3.0]), np.array([0.0])) == 3.0
