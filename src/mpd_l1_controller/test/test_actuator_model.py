"""The design actuator model in the predictor (``predictor_input: actuator_model``): F̂(s)
stepped exactly, the predictor's input integral, and the controller with the adaptation frozen
against an independent exact discretisation of (10), (11a) and (12) with F̂ u_c."""

import math

import numpy as np
import pytest
from mpd_l1_controller.actuator_model import ActuatorModel
from mpd_l1_controller.adaptive_laws import gradient_loop_number
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.params import L1Params
from scipy.linalg import expm

T = 0.05
FROZEN = {"gamma_omega": 0.0, "gamma_theta": 0.0, "gamma_sigma": 0.0}


def _rk4_period(x, u, a, wn, zeta, steps=2000):
    """[p, v, v̇]' = [v + a p, v̇, wn² (u − v) − 2 ζ wn v̇] over T by fine RK4 (p starts at 0:
    p(T) is the integral ∫ e^{a (T − s)} v(s) ds)."""
    def f(y):
        return np.array([a * y[0] + y[1], y[2], wn ** 2 * (u - y[1]) - 2.0 * zeta * wn * y[2]])
    y, h = np.array([0.0, *x]), T / steps
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


@pytest.mark.parametrize(("wn", "zeta", "a"), [(1.0, 0.7, -0.15), (1.7, 0.55, -0.4)])
def test_the_model_steps_f_exactly_and_gives_the_predictor_integral(wn, zeta, a):
    model = ActuatorModel(wn, zeta, a, T)
    model.reset(0.3)
    assert (model.v, model.v_dot) == (0.3, 0.0)
    # at rest the opening is constant: its integral is Φ(a, T) u
    assert model.integral(0.3) == pytest.approx(math.expm1(a * T) / a * 0.3, rel=1e-12)
    for u in (0.8, 0.8, 0.1, 0.55):
        expected = _rk4_period((model.v, model.v_dot), u, a, wn, zeta)
        assert model.integral(u) == pytest.approx(expected[0], rel=1e-10)
        model.step(u)
        assert (model.v, model.v_dot) == pytest.approx(tuple(expected[1:]), rel=1e-10)


def test_a_batch_of_models_equals_the_single_ones():
    batch, singles = ActuatorModel(1.0, 0.7, -0.25, T), [ActuatorModel(1.0, 0.7, -0.25, T)
                                                         for _ in range(3)]
    u0 = np.array([0.2, 0.5, 0.9])
    batch.reset(u0)
    for m, u in zip(singles, u0, strict=True):
        m.reset(float(u))
    for k in range(20):
        u = u0 + 0.01 * k * np.array([1.0, -2.0, 0.5])
        got = batch.integral(u)
        batch.step(u)
        for i, m in enumerate(singles):
            assert got[i] == m.integral(float(u[i]))
            m.step(float(u[i]))
            assert (batch.v[i], batch.v_dot[i]) == (m.v, m.v_dot)


def test_the_model_needs_a_positive_frequency_and_damping():
    with pytest.raises(ValueError, match="actuator model needs wn > 0 and zeta > 0"):
        ActuatorModel(0.0, 0.7, -0.15, T)


def test_the_loop_number_uses_the_predictor_pole():
    base = L1Params.paper(gamma_omega=3.0, gamma_theta=2e-5, gamma_sigma=0.7)
    fed_back = base.replace(predictor_gain=0.35)
    assert gradient_loop_number(fed_back, T) == pytest.approx(
        gradient_loop_number(base.replace(a_m=-0.5), T), rel=1e-12)


@pytest.mark.parametrize("tau_0", [0.0, 0.15])
@pytest.mark.parametrize("k_sp", [0.0, 0.3])
def test_frozen_adaptation_follows_the_exact_predictor_and_law_with_the_model(tau_0, k_sp):
    wn, zeta = 1.7, 0.55
    params = L1Params.paper(tau_0=tau_0, a_r=0.0, rate_limit=0.1, design_actuator_wn=wn,
                      design_actuator_zeta=zeta, predictor_input="actuator_model",
                      predictor_gain=k_sp, **FROZEN)
    ctl = L1Controller(params, T)
    p0, u0, r = 331.0, 0.3, 336.0
    ctl.reset(p0, u0, r)
    w0, k, a_m = params.omega_0, params.k, params.a_m
    sigma0 = -a_m * p0 - w0 * u0
    # [p̂, v, v̇]' = [[a_m − k_sp, ω_0, 0], [0, 0, 1], [0, −wn², −2ζwn]] x
    #              + [σ_0 + k_sp p̄, 0, wn² u] with p̄ and u held over T
    a = np.array([[a_m - k_sp, w0, 0.0], [0.0, 0.0, 1.0], [0.0, -wn ** 2, -2.0 * zeta * wn]])
    aug = np.zeros((5, 5))
    aug[:3, :3] = a
    aug[0, 3], aug[2, 4] = 1.0, wn ** 2
    ad = expm(aug * T)
    n = round(tau_0 / T)
    x = np.array([p0, u0, 0.0])  # the predictor with F̂ u_c(t − τ_0)
    v_law = np.array([u0, 0.0])  # F̂ u_c(t) for η̂
    history, u = [u0] * (n + 1), u0
    for step in range(80):
        p_fb = 331.0 + 3.0 * math.sin(0.09 * step)
        eta = w0 * v_law[0] + sigma0  # (12) with η̂ = ω_0 F̂ u_c + σ_0, D = 1/s
        new = min(max(min(max(u - k * T * (eta + a_m * r), 0.0), 1.0), u - 0.1 * T), u + 0.1 * T)
        history = history[1:] + [new]
        x = (ad @ np.array([*x, sigma0 + k_sp * p_fb, history[0]]))[:3]
        v_law = (ad @ np.array([0.0, *v_law, 0.0, new]))[1:3]
        out = ctl.step(p_fb, r)
        assert out.u_c == pytest.approx(new, rel=1e-12, abs=1e-12), step
        assert out.p_hat == pytest.approx(x[0], rel=1e-11), step
        assert out.eta_hat == pytest.approx(eta, rel=1e-11, abs=1e-9), step
        assert ctl.actuator.v == pytest.approx(x[1], rel=1e-11)
        assert ctl.actuator_law.v == pytest.approx(v_law[0], rel=1e-11)
        u = new


def test_a_fresh_model_is_at_rest_at_the_closed_choke():
    model = ActuatorModel(1.0, 0.7, -0.15, T)
    assert (model.v, model.v_dot) == (0.0, 0.0)
    assert model.integral(0.0) == 0.0
    model.step(0.0)
    assert (model.v, model.v_dot) == (0.0, 0.0)


@pytest.mark.parametrize(("wn", "zeta", "a"), [(0.0, 0.7, -0.15), (1.0, 0.0, -0.15),
                                               (1.0, -0.1, -0.15), (math.nan, 0.7, -0.15),
                                               (1.0, 0.7, math.inf)])
def test_a_model_without_a_positive_wn_and_zeta_is_refused(wn, zeta, a):
    with pytest.raises(ValueError, match=r"^actuator model needs wn > 0 and zeta > 0, got "):
        ActuatorModel(wn, zeta, a, T)
