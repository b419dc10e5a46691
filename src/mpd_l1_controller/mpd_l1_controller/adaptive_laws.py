"""Sampled-data adaptive laws of the L1 controller, both writing the same predictor state.

* :class:`GradientLaw`: the paper's projection gradient laws (11a-c), one gain per channel
  (Γ_ω, Γ_θ, Γ_σ), with the predictor (10) or its delay-aware form (Remark 2). Semi-implicit:
  the estimates are updated first from the current prediction error, then the predictor is
  stepped exactly over T with them held. For a frozen regressor x = (u, p, 1) the (x·θ̃, p̃)
  loop then has discrete poles with product e^{a_m T} and trace 1 + e^{a_m T} − Φ T R_Γ,
  R_Γ = Γ_ω u² + Γ_θ p² + Γ_σ (the Γ-weighted regressor norm), so it is stable exactly when
  Φ(a_m, T) T R_Γ < 2 (1 + e^{a_m T}); :func:`gradient_loop_number` is the left side over the
  right side at the largest regressor (u_max, p_max), and must stay below 1.
* :class:`PiecewiseConstantLaw`: the piecewise-constant law of Hovakimyan and Cao (2010,
  Sec. 3.3), σ̂(kT) = −Φ(T)⁻¹ e^{a_m T} p̃(kT), with ω̂ = ω_0 and θ̂ = 0 fixed, stable for
  any T. Its predictor is written around the reference, p̂' = a_m (p̂ − r) + ω_0 u + σ̂, so
  that σ̂ only has to carry the small residual instead of a_m p_bit (about 80 bar/s).
"""

from __future__ import annotations

import math

from mpd_common.batch import clip
from mpd_common.discretize import phi
from mpd_common.projection import proj_step

from .params import L1Params


def gradient_loop_number(params: L1Params, T: float) -> float:
    """Φ(a_p, T) T R_Γ / (2 (1 + e^{a_p T})) at the largest input and p = p_max: < 1 is
    stable at T (s).

    a_p = a_m − k_sp is the predictor's pole (a_m without the error feedback k_sp).

    R_Γ = Γ_ω u_max² + Γ_θ p_max² + Γ_σ (u_max scaled at p_choke = p_max with
    input_scaling: sqrt_dp, :attr:`L1Params.input_max`). Each channel's share of the number is
    its term of R_Γ; the adaptation frequency of the loop is about sqrt(R_Γ) (rad/s).
    """
    e = math.exp(params.a_p * T)
    r_gamma = (params.gamma_omega * params.input_max ** 2 + params.gamma_theta * params.p_max ** 2
               + params.gamma_sigma)
    return phi(params.a_p, T) * T * r_gamma / (2.0 * (1.0 + e))


class _SampledLaw:
    """State and ZOH coefficients e^{a_m T}, Φ(a_m, T) shared by both laws."""

    def __init__(self, params: L1Params, T: float) -> None:
        self.params = params
        self.T = T
        self._e = math.exp(params.a_p * T)
        self._phi = phi(params.a_p, T)
        self.p_hat = 0.0
        self.omega_hat = params.omega_0
        self.theta_hat = 0.0
        self.sigma_hat = 0.0


class GradientLaw(_SampledLaw):
    """Projection gradient laws (11a-c) with the semi-implicit predictor update."""

    name = "gradient"

    def __init__(self, params: L1Params, T: float) -> None:
        number = gradient_loop_number(params, T)
        if number >= 1.0:
            raise ValueError(
                f"gamma_omega = {params.gamma_omega}, gamma_theta = {params.gamma_theta}, "
                f"gamma_sigma = {params.gamma_sigma} make the sampled gradient law unstable at "
                f"T = {T} s: Phi T (G_w u_max^2 + G_t p_max^2 + G_s) / (2 (1 + e^(a_m T))) = "
                f"{number:.3g} >= 1 (p_max = {params.p_max} bar); lower the gains or use "
                f"law = piecewise_constant")
        super().__init__(params, T)

    def reset(self, p_fb: float, u_c: float, r: float) -> None:
        """Bumpless start: p̂ = p_fb and σ̂ such that ṗ̂ = 0 with the current opening u_c."""
        p = self.params
        self.p_hat = p_fb
        self.omega_hat = p.omega_0
        self.theta_hat = 0.0
        sigma = -p.a_m * p_fb - p.omega_0 * u_c
        self.sigma_hat = clip(sigma, p.sigma_min, p.sigma_max)

    def update(self, p_fb: float, u_delayed: float, r: float) -> None:
        """(11a-c) from the prediction error p̃ = p̂ − p_fb at this sample."""
        p, T = self.params, self.T
        err = self.p_hat - p_fb
        self.omega_hat = proj_step(self.omega_hat, -err * u_delayed, p.gamma_omega * T,
                                   p.omega_min, p.omega_max, p.proj_eps)  # (11a)
        self.theta_hat = proj_step(self.theta_hat, -err * p_fb, p.gamma_theta * T,
                                   p.theta_min, p.theta_max, p.proj_eps)  # (11b)
        self.sigma_hat = proj_step(self.sigma_hat, -err, p.gamma_sigma * T,
                                   p.sigma_min, p.sigma_max, p.proj_eps)  # (11c)

    def control_terms(self, p_fb: float, r: float) -> tuple[float, float]:
        """(ω_u, rest) with η̂ − k_g r = ω_u u_c + rest for the control law (12)."""
        return self.omega_hat, self.theta_hat * p_fb + self.sigma_hat - self.params.k_g * r

    def eta(self, u_c: float, p_fb: float) -> float:
        """η̂ = ω̂ u_c + θ̂ p̄_bit + σ̂ (bar/s)."""
        return self.omega_hat * u_c + self.theta_hat * p_fb + self.sigma_hat

    def predict(self, p_fb: float, u_delayed: float, r: float, u_integral=None) -> None:
        """(10) / Remark 2 stepped exactly over T with the input u_c(t − τ_0) held.

        With the error feedback k_sp, (10) reads p̂' = a_m p̂ + ω̂ v + θ̂ p̄ + σ̂ − k_sp (p̂ − p̄),
        i.e. pole a_p = a_m − k_sp and p̄ entering with θ̂ + k_sp. ``u_integral`` is
        ∫₀ᵀ e^{a_p (T − s)} v(s) ds of the predictor's input v over the period (the actuator
        model's, actuator_model.py); None: v = u_c(t − τ_0) held, whose integral is Φ u.
        """
        theta = self.theta_hat + self.params.predictor_gain
        if u_integral is None:
            drive = self.omega_hat * u_delayed + theta * p_fb + self.sigma_hat
            self.p_hat = self._e * self.p_hat + self._phi * drive
        else:
            drive = theta * p_fb + self.sigma_hat
            self.p_hat = self._e * self.p_hat + self._phi * drive + self.omega_hat * u_integral


class PiecewiseConstantLaw(_SampledLaw):
    """Piecewise-constant adaptive law (Hovakimyan and Cao) around the reference.

    At every sample the law makes the predictor error one step ahead vanish, which leaves
    the identity p_fb = p̂ + Φ e^{−a_m T} σ̂ between samples. The control law therefore drives
    ω_0 u + (1 − a_m Φ e^{−a_m T}) σ̂ to zero rather than ω_0 u + σ̂: that places the
    equilibrium of p_fb (not of the predictor) at r and removes the O(T) steady-state offset.
    """

    name = "piecewise_constant"

    def __init__(self, params: L1Params, T: float) -> None:
        super().__init__(params, T)
        self._gain = -self._e / self._phi
        self._sigma_scale = 1.0 - params.a_m * self._phi / self._e

    def reset(self, p_fb: float, u_c: float, r: float) -> None:
        """Bumpless start at p̂ = p_fb with σ̂ balancing the current opening."""
        p = self.params
        self.p_hat = p_fb
        sigma = -p.a_m * (p_fb - r) - p.omega_0 * u_c
        self.sigma_hat = clip(sigma, p.sigma_min, p.sigma_max)

    def update(self, p_fb: float, u_delayed: float, r: float) -> None:
        """σ̂(kT) = −Φ(T)⁻¹ e^{a_m T} (p̂(kT) − p_fb(kT)), within the σ bounds."""
        p = self.params
        sigma = self._gain * (self.p_hat - p_fb)
        self.sigma_hat = clip(sigma, p.sigma_min, p.sigma_max)

    def control_terms(self, p_fb: float, r: float) -> tuple[float, float]:
        """(ω_u, rest) of the control law's integrand."""
        return self.omega_hat, self._sigma_scale * self.sigma_hat

    def eta(self, u_c: float, p_fb: float) -> float:
        """η̂ = ω_0 u_c + σ̂ (bar/s)."""
        return self.omega_hat * u_c + self.sigma_hat

    def predict(self, p_fb: float, u_delayed: float, r: float) -> None:
        """p̂' = a_m (p̂ − r) + ω_0 u_c(t − τ_0) + σ̂, exact over T."""
        drive = self.omega_hat * u_delayed + self.sigma_hat
        self.p_hat = r + self._e * (self.p_hat - r) + self._phi * drive


def make_law(params: L1Params, T: float) -> GradientLaw | PiecewiseConstantLaw:
    """The adaptive law selected by ``params.law``."""
    if params.law == "gradient":
        return GradientLaw(params, T)
    return PiecewiseConstantLaw(params, T)
