"""The estimator of eqs. (2)-(5): state predictor, projection update laws, low-pass filters.

Sampled-data form (sample time T). Each step first updates the estimates q̂_bit and ζ̂ from the
current prediction errors (3a, 3b), then advances the predictors (2a, 2b) with those estimates
held: the stiff output-injection term −k(ξ̂ − y) decays exactly (factor e^{−aT}), the model
term is integrated over T as the plant integrates its own. This split matters: an exact ZOH
step of (2a) with the measured p_pump held would scale the model term by (1 − e^{−aT})/(aT)
and bias q̂_bit by that factor times q_pump − q_bit (13 % at a = 28 1/s, T = 10 ms), while
forward Euler of (2) diverges once k1 β_d T / V_d > 2. The semi-implicit form is stable for
(ω T)² < 2 (1 + e^{−2ζωT}), i.e. up to ω ≈ 140 rad/s at 10 ms; see :func:`error_poles`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from mpd_common.batch import clip
from mpd_common.discretize import LowPass
from mpd_common.projection import proj_step

from .params import EstimatorParams


class Estimate(NamedTuple):
    """Output of one estimator step: p̄_bit, ζ̄ (bar), q̄_bit (m³/s) and diagnostics."""

    p_bit: float  #: p̄_bit = ζ̄ − F_d q̄_bit² (5), bar
    q_bit: float  #: q̄_bit = C_1(s) q̂_bit (4a), m³/s
    zeta: float  #: ζ̄ = C_2(s) ζ̂ (4b), bar
    q_bit_hat: float  #: unfiltered q̂_bit, m³/s
    zeta_hat: float  #: unfiltered ζ̂, bar
    p_pump_err: float  #: ξ̂₁ − p_pump, bar
    q_bit_residual: float  #: ξ̂₂ − q̂_bit, m³/s


def error_poles(params: EstimatorParams, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete poles of the two linearised error loops of the sampled estimator.

    Loop state (q̃, e): q̃⁺ = q̃ + TΓ e; e⁺ = α e − T b q̃⁺ with α = e^{−kbT}
    (b = β_d/V_d for loop 1, 1/M_d for loop 2). Both must lie inside the unit circle.
    """
    loops = []
    for k, gamma, b in ((params.k1, params.gamma_1, params.beta_d / params.V_d),
                        (params.k2, params.gamma_2, 1.0 / params.M_d)):
        alpha = math.exp(-k * b * T)
        beta = T * b
        g = T * gamma
        loops.append(np.linalg.eigvals(np.array([[1.0, g], [-beta, alpha - beta * g]])))
    return loops[0], loops[1]


def check_stable(params: EstimatorParams, T: float) -> None:
    """Raise ValueError with the reason if the sampled estimator is unstable at T (s)."""
    if not (T > 0.0 and math.isfinite(T)):
        raise ValueError(f"estimator sample time must be positive, got {T}")
    for name, poles in zip(("loop 1 (k1, gamma_1)", "loop 2 (k2, gamma_2)"),
                           error_poles(params, T), strict=True):
        radius = float(np.max(np.abs(poles)))
        if radius >= 1.0:
            raise ValueError(f"estimator {name} is unstable at T = {T} s: discrete pole "
                             f"radius {radius:.3f} >= 1; lower the gains or the sample time")


class BottomholeEstimator:
    """Estimates p_bit and q_bit from top-side measurements only (Remark 1).

    Call :meth:`reset` with the first measurement (or let :meth:`step` do it), then
    :meth:`step` once per sample (floats, or arrays for a batch of runs). The estimator is
    initialised at the equilibrium the measurement implies (q̂_bit = q_pump,
    ζ̂ = p_pump + ρ_d g h_bit), so a start or a restart on a steady rig causes no transient.
    """

    def __init__(self, params: EstimatorParams, T: float) -> None:
        self.T = T
        self.set_params(params)
        self.initialised = False
        self.xi_1 = self.xi_2 = self.q_bit_hat = self.zeta_hat = 0.0
        self.q_bit_bar = self.zeta_bar = 0.0

    def set_params(self, params: EstimatorParams) -> None:
        """Change parameters, keeping the state (estimates are clipped into the new bounds)."""
        T = self.T
        check_stable(params, T)
        self.params = params
        self._lp1 = LowPass(params.c1, T)
        self._lp2 = LowPass(params.c2, T)
        self._rho_gh = params.rho_d * params.g * params.h_bit
        self._bT1 = T * params.beta_d / params.V_d
        self._bT2 = T / params.M_d
        self._e1 = math.exp(-params.k1 * self._bT1)
        self._e2 = math.exp(-params.k2 * self._bT2)
        if getattr(self, "initialised", False):
            self.q_bit_hat = clip(self.q_bit_hat, params.q_bit_min, params.q_bit_max)
            self.zeta_hat = clip(self.zeta_hat, params.zeta_min, params.zeta_max)

    def reset(self, p_pump: float, q_pump: float) -> None:
        """Initialise at the equilibrium implied by a measurement (bar, m³/s)."""
        p = self.params
        self.xi_1 = p_pump
        self.q_bit_hat = clip(q_pump, p.q_bit_min, p.q_bit_max)
        self.xi_2 = self.q_bit_hat
        self.zeta_hat = clip(p_pump + self._rho_gh, p.zeta_min, p.zeta_max)
        self.q_bit_bar = self.q_bit_hat
        self.zeta_bar = self.zeta_hat
        self.initialised = True

    def step(self, p_pump: float, q_pump: float) -> Estimate:
        """Process one top-side sample (p_pump in bar, q_pump in m³/s) and return the estimate."""
        if not self.initialised:
            self.reset(p_pump, q_pump)
        p, T = self.params, self.T
        # (3a): q̂_bit' = Γ₁ Proj(q̂_bit, ξ̃₁), ξ̃₁ = ξ̂₁ − p_pump
        err_1 = self.xi_1 - p_pump
        q_hat = proj_step(self.q_bit_hat, err_1, p.gamma_1 * T, p.q_bit_min, p.q_bit_max,
                          p.proj_eps)
        # (2a): injection term exact over T, model term (β_d/V_d)(q_pump − q̂) integrated
        self.xi_1 = p_pump + err_1 * self._e1 + self._bT1 * (q_pump - q_hat)
        # (3b): ζ̂' = Γ₂ Proj(ζ̂, ξ̂₂ − q̂_bit)
        err_2 = self.xi_2 - q_hat
        zeta_hat = proj_step(self.zeta_hat, err_2, p.gamma_2 * T, p.zeta_min, p.zeta_max,
                             p.proj_eps)
        # (2b): injection term exact over T, model term (p_pump + ρ_d g h − ζ̂)/M_d integrated
        self.xi_2 = q_hat + (self.xi_2 - q_hat) * self._e2 + self._bT2 * (
            p_pump + self._rho_gh - zeta_hat)
        self.q_bit_hat, self.zeta_hat = q_hat, zeta_hat
        # (4a), (4b): C_i(s) = c_i/(s + c_i), exact ZOH
        self.q_bit_bar = self._lp1.step(self.q_bit_bar, q_hat)
        self.zeta_bar = self._lp2.step(self.zeta_bar, zeta_hat)
        # (5): p̄_bit = ζ̄ − F_d q̄_bit²  (q|q| keeps the sign for reversed flow)
        p_bar = self.zeta_bar - p.F_d * self.q_bit_bar * abs(self.q_bit_bar)
        return Estimate(p_bar, self.q_bit_bar, self.zeta_bar, q_hat, zeta_hat, err_1, err_2)
