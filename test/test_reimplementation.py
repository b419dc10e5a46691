"""An independent re-implementation of the paper's estimator and L1 law agrees with the cores.

The estimator of eqs. (2)-(5) and the L1 controller of eqs. (10)-(12) with Remark 2 are
written again here, from the paper and PAPER_NOTES (not from the cores), in plain scalar
Python with the paper's Section 5 values, and driven by what an offline run recorded: the
estimator by the run's p_pump and q_pump, the controller by the run's p̄_bit and r at its
control instants (open loop on the recorded feedback, so equal laws give equal outputs).
Where the paper leaves a choice open, the one the rig documents is taken (docs/model.md):
- sampled form: the adaptive laws first (forward Euler on the error at the sample), then
  each predictor stepped exactly with the estimates held; the filters (4) are exact ZOH;
- (11a)'s regressor under a delay is u(t - τ_0), the input that produced the error;
- the set-point prefilter (a_r, not in the paper) gives the target k_g r_d(k+1) plus the
  period's mean slope of r_d.
Any change to an equation of a core (a sign, a gain, a regressor, the order of the updates)
moves the recorded columns away from this second implementation by far more than rounding.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque

import numpy as np
import pytest
from mpd_l1_controller.params import PAPER_DESIGN
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario

T_EST = 0.01  # s, the estimator's sample time (the plant's)
T_CTRL = 0.05  # s, the controller's period
RHO_G_H = 0.0125 * 9.8 * 2000.0  # bar, rho_d g h_bit of the paper's well


def proj(theta: float, y: float, lo: float, hi: float, eps: float = 0.1) -> float:
    """Pomet-Praly projection on [lo, hi] with boundary layer eps (Hovakimyan & Cao, B.3)."""
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    f = ((1 + eps) * (theta - c) ** 2 - h * h) / (eps * h * h)
    return y * (1 - f) if f > 0 and y * (theta - c) > 0 else y


def estimate(p_pump: np.ndarray, q_pump: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """p̄_bit [bar] and q̄_bit [m³/s] of eqs. (2)-(5), started at the equilibrium of (1a), (1d)."""
    beta_d, v_d, m_d, f_d = 14000.0, 28.3, 5700.0, 165000.0
    k1, gamma_1, k2, gamma_2, c1, c2 = 0.0566, 0.8086, 79800.0, 570000.0, 20.0, 20.0
    c_d = v_d / beta_d
    e1, e2 = math.exp(-k1 / c_d * T_EST), math.exp(-k2 / m_d * T_EST)
    a1, a2 = math.exp(-c1 * T_EST), math.exp(-c2 * T_EST)
    xi1, q_hat = p_pump[0], q_pump[0]
    xi2, zeta_hat = q_hat, p_pump[0] + RHO_G_H
    q_bar, zeta_bar = q_hat, zeta_hat
    p_out, q_out = np.empty(len(p_pump)), np.empty(len(p_pump))
    for k, (p, q) in enumerate(zip(p_pump, q_pump, strict=True)):
        err1 = xi1 - p  # (3a): q̂' = Γ1 Proj(q̂, ξ1 - p_pump)
        q_hat = min(max(q_hat + gamma_1 * T_EST * proj(q_hat, err1, -0.01, 0.1), -0.01), 0.1)
        xi1 = p + err1 * e1 + T_EST / c_d * (q - q_hat)  # (2a)
        err2 = xi2 - q_hat  # (3b): ζ̂' = Γ2 Proj(ζ̂, ξ2 - q̂)
        zeta_hat = min(max(zeta_hat + gamma_2 * T_EST * proj(zeta_hat, err2, 0.0, 2000.0),
                           0.0), 2000.0)
        xi2 = q_hat + err2 * e2 + T_EST / m_d * (p + RHO_G_H - zeta_hat)  # (2b)
        q_bar = a1 * q_bar + (1 - a1) * q_hat  # (4)
        zeta_bar = a2 * zeta_bar + (1 - a2) * zeta_hat
        p_out[k], q_out[k] = zeta_bar - f_d * q_bar * abs(q_bar), q_bar  # (5)
    return p_out, q_out


@dataclasses.dataclass
class PaperL1:
    """Eqs. (10)-(12), D(s) = 1/s, with Remark 2's u(t - τ_0) in the predictor."""

    k: float
    gamma_omega: float
    a_r: float
    tau_0: float = 0.0
    a_m: float = -0.15
    gamma_theta: float = 1.3e-5
    gamma_sigma: float = 1.5
    omega_0: float = -4.97

    def start(self, p_fb: float, u: float) -> None:
        """p̂ = p̄, ω̂ = ω_0, θ̂ = 0, σ̂ such that p̂' = 0 at the opening u (bumpless)."""
        self.p_hat, self.omega, self.theta, self.u, self.r_d = p_fb, self.omega_0, 0.0, u, p_fb
        self.sigma = -(self.a_m * p_fb + self.omega_0 * u)
        self.history = deque([u] * (round(self.tau_0 / T_CTRL) + 1))

    def step(self, p_fb: float, r: float) -> dict[str, float]:
        """One control period on the fed-back p̄_bit [bar] and set-point r [bar]."""
        p_tilde = self.p_hat - p_fb
        u_delayed = self.history[0]
        self.omega = min(max(self.omega + self.gamma_omega * T_CTRL * proj(  # (11a)
            self.omega, -p_tilde * u_delayed, -8.5, -2.4), -8.5), -2.4)
        self.theta = min(max(self.theta + self.gamma_theta * T_CTRL * proj(  # (11b)
            self.theta, -p_tilde * p_fb, -1.0, 1.0), -1.0), 1.0)
        self.sigma = min(max(self.sigma + self.gamma_sigma * T_CTRL * proj(  # (11c)
            self.sigma, -p_tilde, -500.0, 500.0), -500.0), 500.0)
        k_g = -self.a_m
        if self.a_r < 0.0:
            r_next = r + (self.r_d - r) * math.exp(self.a_r * T_CTRL)
            target = k_g * r_next + (r_next - self.r_d) / T_CTRL
            self.r_d = r_next
        else:
            target = k_g * r
        # (12) with D = 1/s: u' = -k (ω̂ u + θ̂ p̄ + σ̂ - target), affine in u, stepped exactly
        b = self.theta * p_fb + self.sigma - target
        u_star = -b / self.omega
        u = u_star + (self.u - u_star) * math.exp(-self.k * self.omega * T_CTRL)
        u = min(max(u, 0.0, self.u - T_CTRL), 1.0, self.u + T_CTRL)  # [0, 1], 1 /s
        self.u = u
        self.history.append(u)
        self.history.popleft()
        e = math.exp(self.a_m * T_CTRL)  # (10) stepped exactly with the input held
        self.p_hat = e * self.p_hat + (e - 1) / self.a_m * (
            self.omega * self.history[0] + self.theta * p_fb + self.sigma)
        return {"u_c": u, "p_bit_hat": self.p_hat, "omega_hat": self.omega,
                "theta_hat": self.theta, "sigma_hat": self.sigma}


@pytest.mark.parametrize("name", ["paper_integrated", "paper_pump_drop", "paper_steps"])
def test_the_estimator_is_eqs_2_to_5(name, offline):
    data = offline.run(name)
    p_bar, q_bar = estimate(data["p_pump"], data["q_pump"])
    assert np.max(np.abs(p_bar - data["p_bit_est"])) < 1e-9  # bar
    assert np.max(np.abs(q_bar - data["q_bit_est"])) < 1e-12  # m³/s
    assert np.max(np.abs(p_bar - data["p_bit"])[data["t"] >= 5.0]) < 1.0  # and it estimates


@pytest.mark.parametrize("name, duration", [("paper_integrated", None), ("paper_steps", None),
                                            ("paper_delay_compensated", 100.0)])
def test_the_l1_controller_with_the_paper_structure_is_eqs_10_to_12(name, duration):
    scenario = get_scenario(name)
    if duration is not None:
        scenario = dataclasses.replace(scenario, duration=duration)
    data = simulate(scenario, {"controller": PAPER_DESIGN}).data
    instants = np.nonzero(np.abs(data["t"] / T_CTRL - np.round(data["t"] / T_CTRL)) < 1e-6)[0]
    tau_0 = float(scenario.initial.get("controller", {}).get("tau_0", 0.0))
    law = PaperL1(k=PAPER_DESIGN["k"], gamma_omega=PAPER_DESIGN["gamma_omega"],
                  a_r=PAPER_DESIGN["a_r"], tau_0=tau_0)
    law.start(data["p_bit_est"][instants[0]], data["z_c"][0])
    rows = [law.step(data["p_bit_est"][i], data["r"][i]) for i in instants]
    for column, tol in (("u_c", 1e-9), ("p_bit_hat", 1e-8), ("omega_hat", 1e-9),
                        ("theta_hat", 1e-12), ("sigma_hat", 1e-8)):
        mine = np.array([row[column] for row in rows])
        assert np.max(np.abs(mine - data[column][instants])) < tol, column
    omega = data["omega_hat"][instants]
    assert np.all(omega < 0.0) and np.ptp(omega) > 1e-3  # ω̂ adapts, and the choke lowers p
