"""The plant-side numbers of the L1 design: input gain ω and θ across the operating envelope.

From eqs. (7)-(8) with the orifice choke: the opening enters ṗ_bit through
ω = φ K_c sqrt(p_choke − p_0), φ = −M_d β_a/(M V_a) < 0, and the p_bit coefficient is
c_p = −2 (M_d F_a − M_a F_d) q_bit / (M M_d) (the printed θ drops the q_bit factor), so that
θ = c_p − a_m.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from mpd_common.units import lpm_to_m3s
from mpd_plant_sim.hydraulics import steady_state
from mpd_plant_sim.params import Inputs, PlantParams


@dataclass(frozen=True)
class Envelope:
    """Ranges of the plant's ω (bar/s per opening) and θ (1/s) over operating points."""

    omega_min: float
    omega_max: float
    theta_min: float
    theta_max: float
    points: int

    @property
    def theta_bound(self) -> float:
        """max |θ| over the envelope: the L of condition (9) for this plant."""
        return max(abs(self.theta_min), abs(self.theta_max))


def input_gain(params: PlantParams, p_choke: float) -> float:
    """ω = −M_d β_a/(M V_a) · K_c sqrt(p_choke − p_0) (bar/s per unit opening)."""
    phi = -params.M_d * params.beta_a / (params.M * params.V_a)
    return phi * params.K_c * math.sqrt(max(p_choke - params.p_0, 0.0))


def p_bit_coefficient(params: PlantParams, q_bit: float) -> float:
    """c_p = −2 (M_d F_a − M_a F_d) q_bit / (M M_d) (1/s), the p_bit term of eq. (7)."""
    return -2.0 * (params.M_d * params.F_a - params.M_a * params.F_d) * q_bit / (
        params.M * params.M_d)


def envelope(a_m: float, params: PlantParams | None = None,
             flows_lpm=(250.0, 600.0, 1000.0), pressures=(300.0, 340.0, 400.0),
             annulus_scale=(0.7, 1.0, 1.3)) -> Envelope:
    """ω and θ over flows (l/min), p_bit (bar) and ±30 % on β_a and F_a (scale factors)."""
    base = params or PlantParams()
    omegas, thetas = [], []
    for q_lpm, p_bit, s_beta, s_fa in itertools.product(flows_lpm, pressures, annulus_scale,
                                                         annulus_scale):
        p = base.replace(beta_a=base.beta_a * s_beta, F_a=base.F_a * s_fa)
        q = lpm_to_m3s(q_lpm)
        try:
            _, p_choke, _ = steady_state(p_bit, q, Inputs(q_pump=q), p)
        except ValueError:
            continue
        omegas.append(input_gain(p, p_choke))
        thetas.append(p_bit_coefficient(p, q) - a_m)
    return Envelope(min(omegas), max(omegas), min(thetas), max(thetas), len(omegas))
