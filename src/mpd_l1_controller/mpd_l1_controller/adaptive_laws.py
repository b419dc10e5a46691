"""Sampled-data adaptive laws of the L1 controller, both writing the same predictor state.

* :class:`GradientLaw`: the paper's projection gradient laws (11a-c) with the predictor (10)
  or its delay-aware form (Remark 2). Semi-implicit: the estimates are updated first from the
  current prediction error, then the predictor is stepped exactly over T with them held. The
  (θ̃, p̃) loop then has discrete poles with product e^{a_m T} and trace
  1 + e^{a_m T} − Φ T Γ R (R = p² + u² + 1, the regressor norm), so it is stable exactly when
  Φ(a_m, T) T Γ R < 2 (1 + e^{a_m T}), i.e. Γ ≲ (2/(p_bit T))²; see :func:`gradient_gamma_max`.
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


def gradient_gamma_max(params: L1Params, T: float) -> float:
    """Largest Γ_c for which the semi-implicit gradient law is stable at T (s) up to p_max."""
    e = math.exp(params.a_m * T)
    regressor = params.p_max ** 2 + params.u_max ** 2 + 1.0
    return 2.0 * (1.0 + e) / (phi(params.a_m, T) * T * regressor)


class _SampledLaw:
    """State and ZOH coefficients e^{a_m T}, Φ(a_m, T) shared by both laws."""

    def __init__(self, params: L1Params, T: float) -> None:
        self.params = params
        self.T = T
        self._e = math.exp(params.a_m * T)
        self._phi = phi(params.a_m, T)
        self.p_hat = 0.0
        self.omega_hat = params.omega_0
        self.theta_hat = 0.0
        self.sigma_hat = 0.0


class GradientLaw(_SampledLaw):
    """Projection gradient laws (11a-c) with the semi-implicit predictor update."""

    name = "gradient"

    def __init__(self, params: L1Params, T: float) -> None:
        gamma_max = gradient_gamma_max(params, T)
        if params.gamma_c >= gamma_max:
            raise ValueError(
                f"gamma_c = {params.gamma_c} makes the sampled gradient law unstable at "
                f"T = {T} s (limit {gamma_max:.3g} for p_bit up to p_max = {params.p_max} bar); "
                f"lower gamma_c or use law = piecewise_constant")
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
        gdt = p.gamma_c * T
        self.omega_hat = proj_step(self.omega_hat, -err * u_delayed, gdt,
                                   p.omega_min, p.omega_max, p.proj_eps)
        self.theta_hat = proj_step(self.theta_hat, -err * p_fb, gdt,
                                   p.theta_min, p.theta_max, p.proj_eps)
        self.sigma_hat = proj_step(self.sigma_hat, -err, gdt,
                                   p.sigma_min, p.sigma_max, p.proj_eps)

    def control_terms(self, p_fb: float, r: float) -> tuple[float, float]:
        """(ω_u, rest) with η̂ − k_g r = ω_u u_c + rest for the control law (12)."""
        return self.omega_hat, self.theta_hat * p_fb + self.sigma_hat - self.params.k_g * r

    def eta(self, u_c: float, p_fb: float) -> float:
        """η̂ = ω̂ u_c + θ̂ p̄_bit + σ̂ (bar/s)."""
        return self.omega_hat * u_c + self.theta_hat * p_fb + self.sigma_hat

    def predict(self, p_fb: float, u_delayed: float, r: float) -> None:
        """(10) / Remark 2 stepped exactly over T with the input u_c(t − τ_0) held."""
        drive = self.omega_hat * u_delayed + self.theta_hat * p_fb + self.sigma_hat
        self.p_hat = self._e * self.p_hat + self._phi * drive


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
