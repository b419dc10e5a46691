"""The L1 control law (12) step by step: with the adaptation frozen the controller must follow
the exact discretisation of u̇_c = −k D[ω_0 u_c + σ_0 − k_g r_ref], its predictor (10) / Remark 2
and its reference trajectory; the state vector, a batch of runs with per-run delays, and the
refusals (sample time, step before reset)."""

import math

import numpy as np
import pytest
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.lead import Lead
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.pi import PIController, PIParams

T = 0.05
FROZEN = {"gamma_omega": 0.0, "gamma_theta": 0.0, "gamma_sigma": 0.0}


def _clip(x, lo, hi):
    return min(max(x, lo), hi)


def _inputs(n):
    """A fed-back pressure that wanders and a set-point with two steps (bar)."""
    p_fb = [330.0 + 4.0 * math.sin(0.07 * k) + 0.5 * math.cos(0.31 * k) for k in range(n)]
    r = [340.0 if k < 15 else (352.0 if k < 45 else 336.0) for k in range(n)]
    return p_fb, r


@pytest.mark.parametrize("a_r", [0.0, -0.2])
@pytest.mark.parametrize("tau_0", [0.0, 0.15])
@pytest.mark.parametrize("lead_tau", [0.0, 0.4])
def test_frozen_adaptation_follows_the_exact_control_law_and_predictor(a_r, tau_0, lead_tau):
    params = L1Params.paper(a_r=a_r, tau_0=tau_0, lead_tau=lead_tau, rate_limit=0.1,
                      design_actuator_wn=1.7, design_actuator_zeta=0.55, **FROZEN)
    ctl = L1Controller(params, T)
    p0, u0, r0 = 331.0, 0.08, 340.0
    ctl.reset(p0, u0, r0)
    w0, k, a_m, k_g = params.omega_0, params.k, params.a_m, params.k_g
    sigma0 = -a_m * p0 - w0 * u0  # bumpless: the predictor starts at rest at p0
    e, ph = math.exp(a_m * T), (math.exp(a_m * T) - 1.0) / a_m
    e_r = math.exp(a_r * T)
    lead = Lead(lead_tau, 1.7, 0.55, T) if lead_tau > 0.0 else None
    n = round(tau_0 / T)
    u, p_hat, r_d = u0, p0, (p0 if a_r < 0.0 else r0)
    history = [u0] * (n + 1)
    p_fb, r = _inputs(80)
    seen_sat = seen_rate = False
    for k_step in range(80):
        if a_r < 0.0:  # r_d' = a_r (r_d − r) stepped exactly; the law is fed r_d + ṙ_d / k_g
            r_next = r[k_step] + e_r * (r_d - r[k_step])
            r_ref = r_next + (r_next - r_d) / T / k_g
            r_d = r_next
        else:
            r_ref = r[k_step]
        drive = w0 * u + sigma0 - k_g * r_ref  # η̂ − k_g r_ref, affine in u
        if lead is None:
            u_inf = (k_g * r_ref - sigma0) / w0
            wanted = u_inf + (u - u_inf) * math.exp(-k * w0 * T)
        else:
            wanted = u - k * T * lead.step(drive)
        sat = _clip(wanted, 0.0, 1.0)
        new = _clip(sat, u - 0.1 * T, u + 0.1 * T)
        history = history[1:] + [new]
        p_hat = e * p_hat + ph * (w0 * history[0] + sigma0)
        out = ctl.step(p_fb[k_step], r[k_step])
        assert out.u_c == pytest.approx(new, rel=1e-12, abs=1e-12), k_step
        assert out.saturated == (sat != wanted) and out.rate_limited == (new != sat)
        assert out.p_hat == pytest.approx(p_hat, rel=1e-12), k_step
        assert out.eta_hat == pytest.approx(w0 * new + sigma0, rel=1e-12)
        assert (out.omega_hat, out.theta_hat) == (w0, 0.0)
        assert out.sigma_hat == pytest.approx(sigma0, rel=1e-12)
        assert ctl.r_d == pytest.approx(r_d if a_r < 0.0 else r0, rel=1e-12)
        seen_sat |= out.saturated
        seen_rate |= out.rate_limited
        u = new
    assert seen_rate and seen_sat  # the steps drive the command into both limits


def test_reset_clamps_the_opening_into_the_command_limits():
    params = L1Params.paper(u_min=0.1, u_max=0.8, **FROZEN)
    for u0, expected in ((1.3, 0.8), (-0.2, 0.1), (0.5, 0.5)):
        ctl = L1Controller(params, T)
        ctl.reset(340.0, u0, 340.0)
        assert ctl.u_c == expected
        assert ctl.state_vector()[8:] == [expected]  # the history starts at the clamped opening


CONTROLLERS = [(L1Controller, L1Params), (PIController, PIParams)]


@pytest.mark.parametrize("bad_t", [0.0, -0.05, math.inf, math.nan])
@pytest.mark.parametrize(("controller", "params"), CONTROLLERS)
def test_a_non_positive_or_non_finite_sample_time_is_refused(controller, params, bad_t):
    with pytest.raises(ValueError) as info:
        controller(params(), bad_t)
    assert str(info.value) == f"controller sample time must be positive, got {bad_t}"


@pytest.mark.parametrize(("controller", "params"), CONTROLLERS)
def test_stepping_before_reset_is_refused(controller, params):
    ctl = controller(params(), T)
    assert not ctl.initialised
    with pytest.raises(RuntimeError) as info:
        ctl.step(340.0, 340.0)
    assert str(info.value) == f"{controller.__name__}.step called before reset()"


def test_a_controller_never_reset_holds_the_nominal_state_and_no_history():
    params = L1Params.paper(tau_0=0.2)
    ctl = L1Controller(params, T)
    assert ctl.state_vector() == [0.0, 0.0, 0.0, params.omega_0, 0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("lead_tau", [0.0, 0.4])
def test_state_vector_layout(lead_tau):
    params = L1Params.paper(tau_0=0.1, lead_tau=lead_tau, a_r=0.0)
    ctl = L1Controller(params, T)
    ctl.reset(335.0, 0.4, 341.0)
    assert ctl.state_vector()[1] == 341.0  # a_r = 0: the trajectory is the set-point itself
    outs = [ctl.step(335.0 + 0.3 * k, 345.0) for k in range(6)]
    x = ctl.state_vector()
    last = outs[-1]
    assert x[0] == last.u_c and x[1] == 341.0
    assert x[2:6] == [last.p_hat, last.omega_hat, last.theta_hat, last.sigma_hat]
    if lead_tau > 0.0:
        assert x[6:8] == [ctl.lead.x0, ctl.lead.x1] and x[6] != 0.0 and x[7] != 0.0
    else:
        assert x[6:8] == [0.0, 0.0]
    assert x[8:] == [o.u_c for o in outs[-3:]]  # τ_0 = 2 samples: 3 commands, oldest first


#: the predictor fed with the actuator model's opening (its two states join the state vector)
ACTUATOR_MODEL = {"predictor_input": "actuator_model", "predictor_gain": 0.1}


@pytest.mark.parametrize("predictor", [{}, ACTUATOR_MODEL])
@pytest.mark.parametrize("lead_tau", [0.0, 0.4])
def test_loading_a_state_vector_continues_the_run_exactly(lead_tau, predictor):
    params = L1Params.paper(tau_0=0.3, lead_tau=lead_tau, a_r=-0.2, **predictor)
    p_fb, r = _inputs(90)
    a = L1Controller(params, T)
    a.reset(331.0, 0.42, 340.0)
    for k in range(30):
        a.step(p_fb[k], r[k])
    b = L1Controller(params, T)  # never reset: the state vector is the whole state
    b.load_state_vector(np.array(a.state_vector()))
    assert b.initialised and b.state_vector() == a.state_vector()
    for k in range(30, 90):
        assert b.step(p_fb[k], r[k]) == a.step(p_fb[k], r[k]), k
        assert b.state_vector() == a.state_vector()


@pytest.mark.parametrize("predictor", [{}, ACTUATOR_MODEL])
@pytest.mark.parametrize("lead_tau", [0.0, 0.4])
def test_a_batch_with_per_run_delays_equals_the_single_runs(lead_tau, predictor):
    taus = np.array([0.0, 0.1, 0.45, 0.2])
    base = L1Params.paper(lead_tau=lead_tau, **predictor)
    batch = L1Controller(base.replace(tau_0=taus), T)
    np.testing.assert_array_equal(batch.n_delay, [0, 2, 9, 4])
    p0 = np.array([331.0, 336.0, 329.0, 340.0])
    u0 = np.array([0.42, 0.38, 0.45, 0.3])
    batch.reset(p0, u0, 340.0)
    singles = []
    for i, tau in enumerate(taus):
        ctl = L1Controller(base.replace(tau_0=float(tau)), T)
        ctl.reset(float(p0[i]), float(u0[i]), 340.0)
        singles.append(ctl)
    p_fb, r = _inputs(70)
    for k in range(70):
        fb = p0 + (np.array(p_fb[k]) - 330.0) * np.array([1.0, -0.5, 2.0, 0.7])
        out = batch.step(fb, r[k])
        for i, ctl in enumerate(singles):
            one = ctl.step(float(fb[i]), r[k])
            for field in one._fields:
                assert getattr(out, field)[i] == getattr(one, field), (k, i, field)


def test_a_batch_reset_at_one_opening_gives_every_run_its_own_command():
    batch = L1Controller(L1Params.paper(tau_0=np.array([0.0, 0.1])), T)
    batch.reset(np.array([331.0, 345.0]), 0.4, 340.0)  # one opening for both runs
    assert batch.u_c.shape == (2,)
    out = batch.step(np.array([331.0, 345.0]), 340.0)
    assert out.u_c[0] < 0.4 < out.u_c[1]  # below the set-point: close; above: open
