"""The two sampled adaptive laws in detail: the loop number's formula and its strict bound, the
state of a law before and after reset, the piecewise-constant law's update and predictor."""

import math

import numpy as np
import pytest
from mpd_common.discretize import phi
from mpd_l1_controller.adaptive_laws import (
    GradientLaw,
    PiecewiseConstantLaw,
    gradient_loop_number,
    make_law,
)
from mpd_l1_controller.params import L1Params

T = 0.05


def test_loop_number_weights_each_gain_by_its_regressor_squared():
    p = L1Params.paper(u_max=0.8, p_max=400.0, gamma_omega=3.0, gamma_theta=2e-5, gamma_sigma=0.7,
                 a_m=-0.3)
    e = math.exp(-0.3 * T)
    r_gamma = 3.0 * 0.8 ** 2 + 2e-5 * 400.0 ** 2 + 0.7
    expected = (e - 1.0) / -0.3 * T * r_gamma / (2.0 * (1.0 + e))
    assert gradient_loop_number(p, T) == pytest.approx(expected, rel=1e-12)


def _exactly_on_the_bound():
    """Gains (Γ_σ only) that put the loop number at exactly 1.0 (to the last bit)."""
    base = L1Params.paper(a_m=-0.5, gamma_omega=0.0, gamma_theta=0.0, gamma_sigma=1.0)
    g = 1.0 / gradient_loop_number(base, T)
    for _ in range(50):
        params = base.replace(gamma_sigma=g)
        number = gradient_loop_number(params, T)
        if number == 1.0:
            return params
        g = np.nextafter(g, 0.0 if number > 1.0 else math.inf)
    raise AssertionError("no gain gives a loop number of exactly 1.0")


def test_the_stability_bound_is_strict_and_the_refusal_gives_the_number():
    params = _exactly_on_the_bound()
    with pytest.raises(ValueError) as info:
        GradientLaw(params, T)
    g = params.gamma_sigma
    assert str(info.value) == (
        f"gamma_omega = 0.0, gamma_theta = 0.0, gamma_sigma = {g} make the sampled gradient "
        f"law unstable at T = {T} s: Phi T (G_w u_max^2 + G_t p_max^2 + G_s) / "
        f"(2 (1 + e^(a_m T))) = 1 >= 1 (p_max = 500.0 bar); lower the gains or use "
        f"law = piecewise_constant")
    below = params.replace(gamma_sigma=float(np.nextafter(g, 0.0)))
    GradientLaw(below, T)  # just inside: accepted
    PiecewiseConstantLaw(params, T)  # the other law has no such bound


@pytest.mark.parametrize("law", ["gradient", "piecewise_constant"])
def test_a_law_before_reset_holds_the_nominal_estimates_and_names_itself(law):
    params = L1Params.paper(law=law)
    ctl_law = make_law(params, T)
    assert ctl_law.name == law
    assert type(ctl_law) is (GradientLaw if law == "gradient" else PiecewiseConstantLaw)
    assert (ctl_law.p_hat, ctl_law.omega_hat, ctl_law.theta_hat, ctl_law.sigma_hat) == (
        0.0, params.omega_0, 0.0, 0.0)
    assert ctl_law.params is params and ctl_law.T == T


def test_gradient_reset_is_bumpless_and_clips_sigma():
    p = L1Params.paper(sigma_min=-60.0, sigma_max=60.0)
    law = GradientLaw(p, T)
    law.omega_hat, law.theta_hat = -3.0, 0.2
    law.reset(340.0, 0.36, 330.0)
    assert (law.p_hat, law.omega_hat, law.theta_hat) == (340.0, p.omega_0, 0.0)
    assert law.sigma_hat == pytest.approx(0.15 * 340.0 + 4.97 * 0.36, rel=1e-15)
    assert law.eta(0.36, 340.0) == pytest.approx(-p.a_m * 340.0, rel=1e-12)  # p̂' = 0
    law.reset(500.0, 0.0, 330.0)  # −a_m · 500 = 75 bar/s > σ_max
    assert law.sigma_hat == 60.0
    law.reset(-500.0, 0.0, 330.0)
    assert law.sigma_hat == -60.0


def test_gradient_predictor_is_the_zoh_step_of_the_reference_model():
    p = L1Params.paper()
    law = GradientLaw(p, T)
    law.reset(340.0, 0.36, 340.0)
    law.omega_hat, law.theta_hat, law.sigma_hat = -5.5, 0.01, 40.0
    law.predict(338.0, 0.3, 340.0)
    drive = -5.5 * 0.3 + 0.01 * 338.0 + 40.0
    assert law.p_hat == pytest.approx(math.exp(p.a_m * T) * 340.0 + phi(p.a_m, T) * drive,
                                      rel=1e-14)
    assert law.control_terms(338.0, 345.0) == pytest.approx(
        (-5.5, 0.01 * 338.0 + 40.0 - p.k_g * 345.0), rel=1e-14)
    assert law.eta(0.3, 338.0) == pytest.approx(drive, rel=1e-14)


def test_piecewise_constant_law_update_predictor_and_control_terms():
    p = L1Params.paper(law="piecewise_constant", sigma_min=-80.0, sigma_max=80.0)
    law = PiecewiseConstantLaw(p, T)
    e, ph = math.exp(p.a_m * T), phi(p.a_m, T)
    law.reset(338.0, 0.4, 340.0)
    assert law.p_hat == 338.0 and (law.omega_hat, law.theta_hat) == (p.omega_0, 0.0)
    assert law.sigma_hat == pytest.approx(-p.a_m * (338.0 - 340.0) - p.omega_0 * 0.4,
                                          rel=1e-14)
    law.update(337.5, 0.4, 340.0)  # σ̂ = −e/Φ (p̂ − p_fb): the next step's error vanishes
    sigma = -e / ph * (338.0 - 337.5)
    assert law.sigma_hat == pytest.approx(sigma, rel=1e-14)
    law.predict(337.5, 0.4, 340.0)
    assert law.p_hat == pytest.approx(340.0 + e * (338.0 - 340.0)
                                      + ph * (p.omega_0 * 0.4 + sigma), rel=1e-14)
    assert law.control_terms(337.5, 340.0) == pytest.approx(
        (p.omega_0, (1.0 - p.a_m * ph / e) * sigma), rel=1e-14)
    assert law.eta(0.4, 337.5) == pytest.approx(p.omega_0 * 0.4 + sigma, rel=1e-14)
    assert (law.omega_hat, law.theta_hat) == (p.omega_0, 0.0)  # fixed by this law
    law.p_hat = 400.0  # a huge error: σ̂ stays within its bounds
    law.update(300.0, 0.4, 340.0)
    assert law.sigma_hat == -80.0
    law.p_hat = 200.0
    law.update(300.0, 0.4, 340.0)
    assert law.sigma_hat == 80.0
