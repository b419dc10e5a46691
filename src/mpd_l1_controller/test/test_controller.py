"""The L1 controller: signs, adaptive laws, stability bound, saturation, delay predictor."""

import math

import numpy as np
import pytest
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.design_check import condition_9, format_report
from mpd_l1_controller.l1_norm import controllable_form, l1_norm
from mpd_l1_controller.params import GENTLE_DESIGN, L1Params


def test_l1_norm_of_known_transfer_functions():
    assert l1_norm([1.0], [1.0, 2.0]) == pytest.approx(0.5, rel=1e-6)
    zeta, wn = 0.3, 2.0
    expected = 1.0 / math.tanh(math.pi * zeta / (2.0 * math.sqrt(1.0 - zeta ** 2)))
    assert l1_norm([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]) == pytest.approx(expected, rel=1e-4)
    # an overdamped, non-negative impulse response: L1 norm = DC gain
    assert l1_norm([6.0], [1.0, 5.0, 6.0]) == pytest.approx(1.0, rel=1e-5)
    with pytest.raises(ValueError, match="not stable"):
        l1_norm([1.0], [1.0, -1.0])
    with pytest.raises(ValueError, match="strictly proper"):
        l1_norm([1.0, 0.0], [1.0, 1.0])
    # a third-order lead-lag (zeros in the numerator): the impulse response changes sign
    # (2s + 1)/(s + 1)³: g = (2t − t²/2) e^{−t}, negative after t = 4; ∫|g| = 1 + 6 e^{−4}
    assert l1_norm([2.0, 1.0], [1.0, 3.0, 3.0, 1.0]) == pytest.approx(1 + 6 * math.exp(-4),
                                                                       rel=1e-4)


def test_the_controllable_form_is_scipys_state_space_form():
    from scipy import signal  # the controller itself does not import scipy.signal (start-up)

    rng = np.random.default_rng(0)
    for order in range(1, 6):
        for num_order in range(order):
            num, den = rng.normal(size=num_order + 1), rng.normal(size=order + 1)
            ours = controllable_form(num, den)
            theirs = signal.tf2ss(num, den)[:3]
            for m, n in zip(ours, theirs, strict=True):
                np.testing.assert_allclose(m, n, rtol=1e-12, atol=1e-12)


def test_condition_9_is_computed_and_reported():
    p = L1Params.paper()
    points = condition_9(p, [p.omega_0], L=0.3)
    (pt,) = points
    assert pt.c_stable and pt.k_omega == pytest.approx(p.k * p.omega_0)
    assert 3.0 < pt.g_norm < 5.0  # ||G||_L1 for the shipped a_m, k and F(s)
    assert pt.product == pytest.approx(pt.g_norm * 0.3)
    assert "not met" in format_report(points)  # sufficient condition, honestly reported
    loose = condition_9(p.replace(k=-0.4), [-9.0])[0]
    assert not loose.c_stable  # k·ω = 3.6 > 1.4 destabilises C(s)


@pytest.mark.parametrize("change, message", [
    ({"a_m": 0.1}, "a_m must be negative"),
    ({"k": 0.08}, "k must be negative"),
    ({"omega_max": 1.0}, "omega bounds"),
    ({"law": "euler"}, "law must be one of"),
    ({"gamma_omega": -1.0}, "gamma_omega must be >= 0"),
    ({"a_r": 0.1}, "a_r must be <= 0"),
    ({"lead_tau": -0.1}, "lead_tau must be >= 0"),
])
def test_invalid_designs_are_refused(change, message):
    with pytest.raises(ValueError, match=message):
        L1Params.paper().replace(**change)


def _ideal_loop(params, sigma_d, seconds=120.0, T=0.05, omega=-4.97, r=340.0, p0=320.0):
    """Plant p' = a_m p + ω u + σ_d exactly (the predictor's own structure)."""
    ctl = L1Controller(params, T)
    u0 = -(params.a_m * p0 + sigma_d) / omega
    ctl.reset(p0, u0, r)
    p = p0
    e = math.exp(params.a_m * T)
    ph = (e - 1.0) / params.a_m
    out = []
    for _ in range(int(seconds / T)):
        o = ctl.step(p, r)
        out.append((p, o.u_c, o.sigma_hat, o.theta_hat, o.omega_hat, o.p_hat))
        p = e * p + ph * (omega * o.u_c + sigma_d)
    return np.array(out)


@pytest.mark.parametrize("law", ["gradient", "piecewise_constant"])
def test_sigma_hat_converges_to_a_constant_disturbance(law):
    # ω known and θ frozen (tight bounds): σ̂ must learn the disturbance alone
    sigma_d = 52.0 + 3.0  # bar/s; the plant at u = 0.36 needs σ = -a_m p - ω u
    params = L1Params.paper(law=law, omega_min=-4.9701, omega_max=-4.9699, theta_min=-1e-9,
                      theta_max=1e-9, gamma_omega=0.004, gamma_theta=0.004,
                      gamma_sigma=0.004, a_r=0.0)
    out = _ideal_loop(params, sigma_d, seconds=600.0)
    late = out[-200:]
    if law == "gradient":
        expected = sigma_d
    else:  # reference-centred predictor: σ̂(kT) = e^{a_m T} (σ_d + a_m r) at steady state
        expected = math.exp(params.a_m * 0.05) * (sigma_d + params.a_m * 340.0)
    assert late[:, 2] == pytest.approx(expected, abs=0.01)
    assert late[:, 0] == pytest.approx(340.0, abs=0.01)


def test_command_stays_in_travel_and_does_not_wind_up():
    params = L1Params.paper()
    ctl = L1Controller(params, 0.05)
    ctl.reset(320.0, 0.36, 340.0)
    # an impossible set-point for 60 s: the command saturates at the closed end ...
    for _ in range(1200):
        o = ctl.step(320.0, 600.0)
        assert params.u_min <= o.u_c <= params.u_max
    assert o.u_c == params.u_min and o.saturated
    # ... and leaves saturation at once when the set-point comes back below the pressure
    steps = 0
    while ctl.step(320.0, 300.0).u_c == params.u_min:
        steps += 1
    assert steps < 20  # within one second: no integrator windup to unwind


def test_rate_limit_bounds_command_changes():
    params = L1Params.paper(rate_limit=0.2)
    ctl = L1Controller(params, 0.05)
    ctl.reset(320.0, 0.36, 340.0)
    prev = 0.36
    for _ in range(100):
        o = ctl.step(320.0, 400.0)
        assert abs(o.u_c - prev) <= 0.2 * 0.05 + 1e-12
        prev = o.u_c


def test_delay_aware_predictor_uses_the_delayed_command():
    params = L1Params.paper(tau_0=0.9)
    ctl = L1Controller(params, 0.05)
    assert ctl.n_delay == 18
    ctl.reset(320.0, 0.36, 340.0)
    ctl.step(320.0, 340.0)
    # the history holds 18 past commands plus the current one
    assert len(ctl._history) == 19 and ctl._history[0] == pytest.approx(0.36)


def test_runtime_holds_the_opening_without_usable_feedback():
    from mpd_l1_controller.runtime import MODE_HOLD, MODE_L1, ControllerRuntime

    rt = ControllerRuntime()
    p_choke = 92.483  # bar, for the default input_scaling: sqrt_dp
    first = rt.process(0.0, 320.0, None, 0.3576, p_choke).command
    assert first.mode == MODE_L1
    held = rt.process(0.05, float("nan"), None, 0.0, p_choke).command
    assert held.mode == MODE_HOLD and held.u_c == first.u_c and held.output is None
    again = rt.process(0.10, 320.0, None, 0.0, p_choke).command
    assert again.mode == MODE_L1 and math.isfinite(again.u_c)


def _run(params, pressures):
    ctl = L1Controller(params, 0.05)
    ctl.reset(340.0, 0.36, 340.0)
    return [ctl.step(p, 340.0) for p in pressures]


#: a 10 bar drop: the command falls into the rate limit at the fifth step (measured with
#: GENTLE_DESIGN, the opening design: the hold does not depend on the gains)
DROP = [340.0] + [330.0] * 5
GENTLE = L1Params(**GENTLE_DESIGN)


@pytest.mark.parametrize("hold", [False, True])
def test_hold_omega_limited_keeps_omega_hat_after_a_limited_command(hold):
    out = _run(GENTLE.replace(hold_omega_limited=hold), DROP)
    assert not any(o.rate_limited or o.saturated for o in out[:4]) and out[4].rate_limited
    assert out[4].omega_hat != out[3].omega_hat  # the step before the limit adapts
    assert out[5].sigma_hat != out[4].sigma_hat  # σ̂ (and θ̂) adapt on
    assert bool(out[5].omega_hat == out[4].omega_hat) is hold


@pytest.mark.parametrize("restart", ["reset", "load_state_vector"])
def test_a_restart_forgets_a_limited_command(restart):
    # the hold acts at the sample after a limited command only: after a reset or a loaded
    # state (which carries no limit, an equilibrium's) the first step adapts ω̂ again
    ctl = L1Controller(GENTLE.replace(hold_omega_limited=True), 0.05)
    ctl.reset(340.0, 0.36, 340.0)
    assert [ctl.step(p, 340.0) for p in DROP][-1].rate_limited
    if restart == "reset":
        ctl.reset(340.0, 0.36, 340.0)
    else:
        ctl.load_state_vector(ctl.state_vector())
    before = ctl.law.omega_hat
    out = ctl.step(330.0, 340.0)
    assert out.omega_hat != before


def test_hold_omega_limited_acts_per_run_in_a_batch():
    # two runs in one batch, only the second driven into the rate limit: only its ω̂ is held,
    # and each run equals the same run alone
    gentle = [340.0] + [345.0] * 5
    params = GENTLE.replace(hold_omega_limited=True)
    batch = _run(params.replace(tau_0=np.array([0.0, 0.0])),
                 [np.array(pair) for pair in zip(gentle, DROP, strict=True)])
    assert not batch[4].rate_limited[0] and batch[4].rate_limited[1]
    assert batch[5].omega_hat[0] != batch[4].omega_hat[0]
    assert batch[5].omega_hat[1] == batch[4].omega_hat[1]
    for i, pressures in enumerate((gentle, DROP)):
        assert _run(params, pressures)[5].omega_hat == batch[5].omega_hat[i]
