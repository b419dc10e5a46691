"""The PI law step by step: integral and proportional action, the limits' flags, the clamping
anti-windup (which direction holds the integral), a batch of runs, and the refusals."""


import numpy as np
import pytest
from mpd_l1_controller.pi import PIController, PIParams

T = 0.05


@pytest.mark.parametrize("error", [-2.0, 3.0])
def test_a_standing_error_ramps_the_command_by_kp_t_over_ti_per_sample(error):
    p = PIParams()
    pi = PIController(p, T)
    pi.reset(340.0 - error, 0.5, 340.0)
    u_i0 = pi.u_i
    assert u_i0 == pytest.approx(0.5 - p.kp * error, rel=1e-15)
    for k in range(1, 21):
        out = pi.step(340.0 - error, 340.0)
        assert out.u_c == pytest.approx(0.5 + k * p.kp * T / p.ti * error, rel=1e-12)
        assert pi.u_i == pytest.approx(u_i0 + k * p.kp * T / p.ti * error, rel=1e-12)
        assert not out.saturated and not out.rate_limited


def test_an_error_step_moves_the_command_by_kp_times_the_step():
    p = PIParams(rate_limit=100.0)
    pi = PIController(p, T)
    pi.reset(340.0, 0.5, 340.0)
    out = pi.step(338.0, 340.0)  # e: 0 -> 2 bar
    assert out.u_c == pytest.approx(0.5 + p.kp * 2.0 * (1.0 + T / p.ti), rel=1e-12)


def test_the_rate_limit_cuts_a_large_step_and_says_so():
    p = PIParams(rate_limit=0.2)
    pi = PIController(p, T)
    pi.reset(340.0, 0.5, 340.0)
    out = pi.step(330.0, 340.0)  # k_p e = -0.47: far more than 0.2 T per sample
    assert out.u_c == pytest.approx(0.5 - 0.2 * T, rel=1e-12)
    assert out.rate_limited and not out.saturated


def test_the_integral_keeps_integrating_when_it_moves_away_from_the_limit():
    """Clamping holds the integral only while it pushes further into the limit."""
    p = PIParams()
    pi = PIController(p, T)
    pi.reset(360.0, 0.0, 340.0)  # e = −20 bar at the closed end: u_I = −k_p · 20 < 0
    u_i = pi.u_i
    out = pi.step(345.0, 340.0)  # e = −5: u_I + k_p e < 0 is cut, but u_I grows (opens)
    assert out.u_c == 0.0 and out.saturated
    assert pi.u_i == pytest.approx(u_i - p.kp * T / p.ti * 5.0, rel=1e-12)
    assert pi.u_i > u_i


def test_the_integral_is_held_while_it_pushes_into_the_limit():
    p = PIParams()
    pi = PIController(p, T)
    pi.reset(300.0, 1.0, 340.0)  # e = +40 ... at the open end, then a large negative error
    u_i = pi.u_i
    out = pi.step(400.0, 340.0)  # wants to open further (u > 1): cut, and u_I pushes up
    assert out.u_c == 1.0 and out.saturated
    assert pi.u_i == u_i


def test_a_batch_holds_the_integral_of_the_saturated_runs_only():
    p = PIParams()
    batch = PIController(p, T)
    p_fb = np.array([320.0, 341.0, 338.0])  # run 0 closed and pushing on; 1, 2 free
    u_c = np.array([0.0, 0.5, 0.5])
    batch.reset(p_fb, u_c, 340.0)
    u_i = batch.u_i.copy()
    out = batch.step(p_fb, 340.0)
    np.testing.assert_array_equal(out.saturated, [True, False, False])
    e = 340.0 - p_fb
    np.testing.assert_allclose(batch.u_i, [u_i[0], u_i[1] + p.kp * T / p.ti * e[1],
                                           u_i[2] + p.kp * T / p.ti * e[2]], rtol=1e-14)
    assert batch.u_i[0] == u_i[0]


def test_reset_clamps_the_opening_into_the_limits():
    pi = PIController(PIParams(u_min=0.1, u_max=0.8), T)
    pi.reset(340.0, 0.95, 340.0)
    assert pi.u_c == 0.8 and pi.step(340.0, 340.0).u_c == 0.8
    pi.reset(340.0, 0.02, 340.0)
    assert pi.u_c == 0.1


def test_a_controller_never_reset_is_at_rest_at_the_closed_end():
    pi = PIController(PIParams(), T)
    assert (pi.u_c, pi.u_i) == (0.0, 0.0) and not pi.initialised
