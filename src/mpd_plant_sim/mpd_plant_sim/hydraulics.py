"""Kaasa's simplified MPD hydraulics: eq. (1) of Li, Hovakimyan, Kaasa, with the orifice choke.

Deviations from the printed equations, each forced by the paper's own numbers:

* Choke law. Eq. (1e) prints q_choke = K_c z_c, yet p_0 is listed and unused; with the printed
  law the steady-state opening at the operating point is 3.02, outside [0, 1]. We use Kaasa's
  orifice law q_choke = K_c z_c sqrt(p_choke − p_0) (opening 0.358 at the same point). Below
  p_0 the choke passes no flow (no reverse flow), and within DP_LIN of p_0 the square root is
  replaced by its secant so that the flow stays Lipschitz in p_choke.
* Friction. F q² is written F q|q| so that the law stays odd when a flow reverses
  (U-tubing after a pump stop); for q ≥ 0 it is the printed term.
* Eqs. (1c) and (1d) are two equations for one state q_bit; their sum eliminates p_bit
  (the dynamics of q_bit) and their difference gives the algebraic p_bit of eq. (6), where
  the annulus friction acts on q_bit + q_res as in (1c).
"""

from __future__ import annotations

import math

import numpy as np
from mpd_common.batch import clip, is_batch, largest, smallest

from .params import Inputs, PlantParams

#: below this differential pressure (bar) the orifice sqrt is linearised (secant through 0).
DP_LIN = 0.05
_ROOT_LIN = 1.0 / math.sqrt(DP_LIN)


def orifice_root(dp):
    """sqrt(dp) of the orifice law (dp in bar): its secant within DP_LIN of 0, 0 below 0."""
    if is_batch(dp):
        return np.where(dp > DP_LIN, np.sqrt(np.maximum(dp, DP_LIN)),
                        np.maximum(dp, 0.0) * _ROOT_LIN)
    if dp > DP_LIN:
        return math.sqrt(dp)
    return dp * _ROOT_LIN if dp > 0.0 else 0.0


def choke_flow(z_c, p_choke, params: PlantParams):
    """Orifice choke law q_choke = K_c z_c sqrt(p_choke − p_0) (m³/s), z_c clamped to [0, 1]."""
    return params.K_c * clip(z_c, 0.0, 1.0) * orifice_root(p_choke - params.p_0)


def p_bit_algebraic(p_pump: float, p_choke: float, q_bit: float, q_res: float,
                    params: PlantParams) -> float:
    """Bottomhole pressure (bar) from eq. (6), with the annulus friction on q_bit + q_res."""
    p = params
    q_ann = q_bit + q_res
    gh = p.g * p.h_bit
    return (p.M_d * (p_choke + p.F_a * q_ann * abs(q_ann) + p.rho_a * gh)
            + p.M_a * (p_pump - p.F_d * q_bit * abs(q_bit) + p.rho_d * gh)) / p.M


def steady_state(p_bit: float, q_bit: float, inputs: Inputs, params: PlantParams):
    """Return (p_pump, p_choke, z_c) of the equilibrium at p_bit (bar) and q_bit = q_pump (m³/s).

    Raises ValueError when the equilibrium needs an opening outside [0, 1] or p_choke ≤ p_0
    (in a batch: for any run).
    """
    p = params
    gh = p.g * p.h_bit
    q_ann = q_bit + inputs.q_res
    p_choke = p_bit - p.F_a * q_ann * abs(q_ann) - p.rho_a * gh
    p_pump = p_bit + p.F_d * q_bit * abs(q_bit) - p.rho_d * gh
    q_choke = q_ann + inputs.q_back - inputs.Va_dot
    if smallest(p_choke) <= p.p_0 + DP_LIN:
        raise ValueError(f"no equilibrium: p_choke = {smallest(p_choke):.2f} bar is at or "
                         "below p_0")
    z_c = q_choke / (p.K_c * orifice_root(p_choke - p.p_0))
    for z in (smallest(z_c), largest(z_c)):
        if not 0.0 <= z <= 1.0:
            raise ValueError(
                f"no equilibrium at p_bit = {p_bit} bar, q_bit = {q_bit} m³/s: "
                f"it needs choke opening {z:.3f}, outside [0, 1]")
    return p_pump, p_choke, z_c
