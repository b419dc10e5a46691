"""The adaptive laws (11a-c) with one gain per channel, their sampled stability bound, and the
delay-aware predictor of Remark 2."""

import math

import numpy as np
import pytest
from mpd_l1_controller.adaptive_laws import GradientLaw, gradient_loop_number
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.runtime import ControllerRuntime

T = 0.05


def _law(**gains):
    law = GradientLaw(L1Params.paper(**gains), T)
    law.reset(340.0, 0.36, 340.0)
    return law


@pytest.mark.parametrize("err", [2.0, -3.0])
def test_each_law_moves_its_estimate_by_minus_gain_t_error_regressor(err):
    # interior of the projection set: Proj(θ, y) = y, so each estimate moves by −Γ T p̃ x
    g = {"gamma_omega": 1.5, "gamma_theta": 2e-5, "gamma_sigma": 2.5}
    law = _law(**g)
    before = (law.omega_hat, law.theta_hat, law.sigma_hat)
    law.p_hat = 340.0 + err  # the predictor is err bar above the fed-back pressure
    law.update(340.0, 0.4, 340.0)
    d_omega, d_theta, d_sigma = (law.omega_hat - before[0], law.theta_hat - before[1],
                                 law.sigma_hat - before[2])
    assert d_omega == pytest.approx(-g["gamma_omega"] * T * err * 0.4, rel=1e-9)  # (11a)
    assert d_theta == pytest.approx(-g["gamma_theta"] * T * err * 340.0, rel=1e-9)  # (11b)
    assert d_sigma == pytest.approx(-g["gamma_sigma"] * T * err, rel=1e-9)  # (11c)
    # a predictor above the plant lowers every estimate (ω u, θ p and σ all shrink)
    assert np.sign(d_omega) == np.sign(d_theta) == np.sign(d_sigma) == -np.sign(err)


@pytest.mark.parametrize("frozen", ["gamma_omega", "gamma_theta", "gamma_sigma"])
def test_a_zero_gain_freezes_exactly_its_channel(frozen):
    law = _law(**{frozen: 0.0})
    before = {"gamma_omega": law.omega_hat, "gamma_theta": law.theta_hat,
              "gamma_sigma": law.sigma_hat}
    law.p_hat = 345.0
    law.update(340.0, 0.4, 340.0)
    after = {"gamma_omega": law.omega_hat, "gamma_theta": law.theta_hat,
             "gamma_sigma": law.sigma_hat}
    for name in after:
        assert (after[name] == before[name]) == (name == frozen), name


def _spectral_radius(params, u, p):
    """The (x·θ̃, p̃) loop of the semi-implicit law at a frozen regressor (u, p, 1)."""
    e = math.exp(params.a_m * T)
    ph = (e - 1.0) / params.a_m
    r = params.gamma_omega * u ** 2 + params.gamma_theta * p ** 2 + params.gamma_sigma
    m = np.array([[e - ph * T * r, ph], [-T * r, 1.0]])
    return max(abs(np.linalg.eigvals(m)))


@pytest.mark.parametrize("scale", [0.5, 0.95, 1.05, 2.0])
def test_loop_number_is_the_stability_boundary_of_the_sampled_law(scale):
    base = L1Params.paper(gamma_omega=300.0, gamma_theta=2e-3, gamma_sigma=200.0)
    number = gradient_loop_number(base, T)
    params = base.replace(gamma_omega=base.gamma_omega * scale / number,
                          gamma_theta=base.gamma_theta * scale / number,
                          gamma_sigma=base.gamma_sigma * scale / number)
    assert gradient_loop_number(params, T) == pytest.approx(scale)
    radius = _spectral_radius(params, params.u_max, params.p_max)
    assert (radius < 1.0) == (scale < 1.0)
    if scale >= 1.0:
        with pytest.raises(ValueError, match="gamma_omega .* gamma_theta .* gamma_sigma"):
            L1Controller(params, T)
    else:
        L1Controller(params, T)


def test_default_gains_share_the_adaptation_between_channels():
    # at the operating point (u = 0.36, p = 340 bar) each channel's Γ x² is the same order:
    # no channel is 10⁶ times slower than another, as a single Γ_c made it
    p = L1Params.paper()
    shares = (p.gamma_omega * 0.36 ** 2, p.gamma_theta * 340.0 ** 2, p.gamma_sigma)
    assert max(shares) / min(shares) < 20.0
    assert gradient_loop_number(p, T) < 0.05  # far inside the sampled stability bound


def test_gamma_c_is_refused_with_the_names_of_the_new_gains():
    with pytest.raises(KeyError, match="gamma_omega, gamma_theta, gamma_sigma"):
        ControllerRuntime({"gamma_c": 0.004})
    rt = ControllerRuntime()
    with pytest.raises(KeyError, match="gamma_omega, gamma_theta, gamma_sigma"):
        rt.set_parameter("gamma_c", 0.01)
    with pytest.raises(ValueError, match="gamma_sigma must be >= 0"):
        L1Params.paper(gamma_sigma=-1.0)


@pytest.mark.parametrize("tau_0", [0.0, 0.9])
def test_delay_predictor_answers_a_command_step_tau_0_later(tau_0):
    # adaptation frozen and the plant held: only the predictor's own input moves p̂
    params = L1Params.paper(tau_0=tau_0, gamma_omega=0.0, gamma_theta=0.0, gamma_sigma=0.0,
                      rate_limit=100.0, a_r=0.0)
    ctl = L1Controller(params, T)
    ctl.reset(340.0, 0.36, 340.0)
    p_hat, u = [], []
    for _ in range(40):  # a far set-point: the command leaves 0.36 at the first sample
        out = ctl.step(340.0, 400.0)
        p_hat.append(out.p_hat)
        u.append(out.u_c)
    assert u[0] < 0.36 - 0.01
    n = round(tau_0 / T)
    # the predictor is stepped with u(t − τ_0): it stays at rest for n samples ...
    assert p_hat[:n] == pytest.approx([340.0] * n, abs=1e-9)
    # ... and then moves by Φ ω̂ (u_0 − 0.36) in the first sample that sees the new command
    jump = (math.exp(params.a_m * T) - 1.0) / params.a_m * params.omega_0 * (u[0] - 0.36)
    assert p_hat[n] - 340.0 == pytest.approx(jump, rel=1e-6)
    assert jump > 0.005
