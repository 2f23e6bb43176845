"""Section 5.1: the surface dynamics against closed forms and the paper's equations."""

import math

import numpy as np
import pytest

from astsmc_harness.studies import surface_dynamics as sf


def test_sign_and_sig_follow_the_project_rules():
    assert sf.sign(0.0) == 0.0 and sf.sign(-3.0) == -1.0 and sf.sign(2.0) == 1.0
    assert sf.sig(-8.0, 1.0 / 3.0) == pytest.approx(-2.0)
    assert sf.sig(0.0, 0.5) == 0.0


def test_mu_is_continuous_at_the_threshold():
    alpha, theta = 1.0 / 3.0, 0.1
    e_star = theta ** (1.0 / (1.0 - alpha))  # |e|^(1-α) = θ
    assert sf.mu(e_star * (1 + 1e-9), alpha, theta) == 1.0
    assert sf.mu(e_star * (1 - 1e-9), alpha, theta) == pytest.approx(1.0, abs=1e-8)


def test_wp_dot_cases_join_continuously():
    alpha, theta, hbar2, edot = 0.5, 0.1, 1.0, 0.7
    e_star = theta ** (1.0 / (1.0 - alpha))
    above = sf.proposed_wp_dot(e_star * (1 + 1e-10), edot, alpha, theta, hbar2)
    below = sf.proposed_wp_dot(e_star * (1 - 1e-10), edot, alpha, theta, hbar2)
    assert below == pytest.approx(above, rel=1e-6)
    at_zero = sf.proposed_wp_dot(0.0, edot, alpha, theta, hbar2)
    assert at_zero == pytest.approx(hbar2 * math.pi / (2 * theta) * edot)
    near_zero = sf.proposed_wp_dot(1e-14, edot, alpha, theta, hbar2)
    assert near_zero == pytest.approx(at_zero, rel=1e-5)


def test_fast_terminal_reaching_time_closed_form():
    # y = e^(2/3): T = (3/2) ln(1 + 2^(2/3)) for c1 = c2 = 1, e0 = 2
    assert sf.fast_terminal_reaching_time(2.0, 1.0, 1.0, 1.0 / 3.0) == pytest.approx(1.5 * math.log(1 + 2 ** (2 / 3)))


@pytest.fixture(scope="module")
def result():
    return sf.simulate_surfaces(e0=2.0, alpha=1.0 / 3.0, thetas=(1.0, 0.1, 0.01), stop=4.0, dt=1e-3)


def test_fast_terminal_integration_matches_the_closed_form(result):
    ft = next(c for c in result.curves if c.theta is None)
    exact = sf.fast_terminal_closed_form(result.t, 2.0, 1.0, 1.0, 1.0 / 3.0)
    assert np.max(np.abs(ft.e - exact)) < 1e-6
    assert ft.metrics["t_reach_1e-06"] == pytest.approx(ft.metrics["t_reach_exact"], abs=5e-3)
    assert np.all(ft.e[result.t > ft.metrics["t_reach_exact"] + 1e-3] == 0.0)


def test_proposed_equals_terminal_law_until_the_switch(result):
    for c in result.curves:
        if c.theta is None:
            continue
        t_sw = c.metrics["t_switch"]
        before = result.t < t_sw - 1e-3
        exact = sf.fast_terminal_closed_form(result.t[before], 2.0, 1.0, 1.0, 1.0 / 3.0)
        assert np.max(np.abs(c.e[before] - exact)) < 1e-6, c.label


def test_proposed_converges_without_crossing_zero(result):
    for c in result.curves:
        if c.theta is not None:
            assert np.all(c.e >= -1e-12)
            assert abs(c.e[-1]) < 1e-3
            # edot is the right-hand side of (22)
            i = len(result.t) // 3
            assert c.edot[i] == pytest.approx(sf.proposed_rate(c.e[i], 1.0 / 3.0, c.theta, 1.0, 1.0))


def test_columns_for_csv(result):
    cols = result.to_columns()
    assert "time" in cols and "fast_terminal.e" in cols and "theta=0.1.edot" in cols
    assert all(len(v) == len(result.t) for v in cols.values())
