"""The tool-frame, stop and saturation metrics of a robot run against a hand computation on a
record of five samples (t = 0, 0.5, ..., 2 s, t_ss = 1 s)."""

import math

import numpy as np
import pytest

from astsmc_harness.core.metrics import metrics_from_signals, orientation_error

t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
EP_MM = np.array([3.0, 4.0, 0.0, 2.0, 0.5])  # ‖p − p_ref‖ at each sample
ANGLE_DEG = np.array([0.0, 10.0, 20.0, 30.0, 170.0])  # angle of R_refᵀ R at each sample
AXIS = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def record() -> dict[str, np.ndarray]:
    p_ref = np.array([0.4, -0.1, 0.6])
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    R_ref = rotation(np.array([0.0, 0.6, 0.8]), 0.7)  # a reference frame that is not the base's
    sig: dict[str, np.ndarray] = {"time": t}
    for i in range(3):
        sig[f"Trajectory.ee_position_ref[{i + 1}]"] = np.full(5, p_ref[i])
        sig[f"Plant.ee_position[{i + 1}]"] = p_ref[i] + 1e-3 * EP_MM * direction[i]
    Rs = [R_ref @ rotation(AXIS, math.radians(a)) for a in ANGLE_DEG]
    for k in range(9):
        r, c = divmod(k, 3)  # row-major
        sig[f"Trajectory.ee_rotation_ref[{k + 1}]"] = np.full(5, R_ref[r, c])
        sig[f"Plant.ee_rotation[{k + 1}]"] = np.array([R[r, c] for R in Rs])
    # two joints: joint 1 saturated at samples 1 and 2 (its command 50 beyond the limit 35)
    cmd = np.array([10.0, 50.0, 50.0, 10.0, 10.0])
    sig["Controller.tau_cmd[1]"] = cmd
    sig["Controller.tau[1]"] = np.clip(cmd, -35.0, 35.0)
    sig["Controller.tau_cmd[2]"] = sig["Controller.tau[2]"] = np.array([1.0, 2.0, 1.0, 1.0, 1.0])
    for j in (1, 2):
        sig[f"Plant.q_true[{j}]"] = sig[f"Trajectory.q_ref[{j}]"] = np.zeros(5)
    # joint 2 beyond its upper limit at samples 2 and 3; one contact
    sig["Plant.at_limit[1]"] = np.zeros(5)
    sig["Plant.at_limit[2]"] = np.array([0.0, 0.0, 1.0, 1.0, 0.0])
    sig["Plant.limit_contacts"] = np.array([0.0, 0.0, 1.0, 1.0, 1.0])
    return sig


def test_end_effector_errors_by_hand():
    m = metrics_from_signals(record(), 2, uses_L=False, t_ss=1.0)
    # trapezoidal ∫ e² dt over [0, 2]: 0.5 ((9+16)/2 + (16+0)/2 + (0+4)/2 + (4+0.25)/2) = 12.3125
    assert m["ee_rms_mm"] == pytest.approx(math.sqrt(12.3125 / 2.0), rel=1e-9)
    # over [1, 2]: 0.5 ((0+4)/2 + (4+0.25)/2) = 2.0625
    assert m["ee_rms_ss_mm"] == pytest.approx(math.sqrt(2.0625), rel=1e-9)
    assert m["ee_max_ss_mm"] == pytest.approx(2.0, rel=1e-9)
    assert m["ee_max_mm"] == pytest.approx(4.0, rel=1e-9)
    # angles 0, 10, 20, 30, 170 deg: 0.5 ((0+100)/2 + (100+400)/2 + (400+900)/2 + (900+28900)/2)
    assert m["rot_rms_deg"] == pytest.approx(math.sqrt(7925.0 / 2.0), rel=1e-9)
    assert m["rot_rms_ss_deg"] == pytest.approx(math.sqrt(0.5 * (650.0 + 14900.0)), rel=1e-9)
    assert m["rot_max_ss_deg"] == pytest.approx(170.0, rel=1e-9)


def test_saturation_and_stops_by_hand():
    m = metrics_from_signals(record(), 2, uses_L=False, t_ss=1.0)
    # saturated at samples 1 and 2, each held 0.5 s: 1 s of the 2 s
    assert m["sat_share"] == pytest.approx(0.5)
    assert m["sat_episodes"] == 1
    assert m["ee_rms_sat_mm"] == pytest.approx(math.sqrt((16.0 + 0.0) / 2))
    assert m["ee_rms_unsat_mm"] == pytest.approx(math.sqrt((9.0 + 4.0 + 0.25) / 3))
    # the episode ends at 1.5 s (2 mm > 1 mm); the tool is within 1 mm at 2.0 s
    assert m["recovery_s"] == pytest.approx(0.5)
    # τ1 = 10, 35, 35, 10, 10 and τ2 = 1, 2, 1, 1, 1: 25 + 25 and 1 + 1
    assert m["tv_tau_total"] == pytest.approx(52.0)
    assert m["limit_contacts"] == 1
    assert m["stops"] == [{"joint": 2, "side": "upper", "first_time": 1.0, "time_beyond": 1.0}]


def test_never_recovered_episode_is_infinite():
    sig = record()
    sig["Controller.tau_cmd[1]"] = np.array([10.0, 10.0, 10.0, 50.0, 50.0])  # saturated to the end
    sig["Controller.tau[1]"] = np.clip(sig["Controller.tau_cmd[1]"], -35.0, 35.0)
    m = metrics_from_signals(sig, 2, uses_L=False, t_ss=1.0)
    assert math.isinf(m["recovery_s"]) and m["sat_episodes"] == 1


def test_orientation_error_near_zero_and_half_turn():
    for angle in (1e-9, 1e-4, math.pi - 1e-7):
        R = rotation(AXIS, angle)[None]
        assert orientation_error(R, np.eye(3)[None])[0] == pytest.approx(angle, rel=1e-7)


def test_two_link_records_have_no_robot_keys():
    sig = {k: v for k, v in record().items() if "ee_" not in k and "limit" not in k}
    m = metrics_from_signals(sig, 2, uses_L=False, t_ss=1.0)
    assert not {"ee_rms_mm", "sat_share", "stops", "tv_tau_total"} & set(m)
