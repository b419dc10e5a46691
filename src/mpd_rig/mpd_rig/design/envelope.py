"""The plant-side numbers of the controller designs: the L1's ω and θ across the operating
envelope, and the open-loop step the PI baseline is tuned on (SIMC rule).

From eqs. (7)-(8) with the orifice choke: the opening enters ṗ_bit through
ω = φ K_c sqrt(p_choke − p_0), φ = −M_d β_a/(M V_a) < 0, and the p_bit coefficient is
c_p = −2 (M_d F_a − M_a F_d) q_bit / (M M_d) (the printed θ drops the q_bit factor), so that
θ = c_p − a_m.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from mpd_common.units import lpm_to_m3s
from mpd_l1_controller.design_check import DesignPoint, condition_9
from mpd_l1_controller.designs import SCALED_9, SEARCH_9  # noqa: F401 (docs name them here)
from mpd_l1_controller.params import L1Params
from mpd_plant_sim.hydraulics import steady_state
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant

from ..offline import nominal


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
             annulus_scale=(0.7, 1.0, 1.3), design: L1Params | None = None) -> Envelope:
    """ω and θ over flows (l/min), p_bit (bar) and ±30 % on β_a and F_a (scale factors).

    ω is per unit of the input ``design`` works on: the opening, or with input_scaling:
    sqrt_dp per unit of v = s z_c (ω divided by the design's scale s at that p_choke).
    """
    base = params or nominal.plant_params()
    omegas, thetas = [], []
    for q_lpm, p_bit, s_beta, s_fa in itertools.product(flows_lpm, pressures, annulus_scale,
                                                         annulus_scale):
        p = base.replace(beta_a=base.beta_a * s_beta, F_a=base.F_a * s_fa)
        q = lpm_to_m3s(q_lpm)
        try:
            _, p_choke, _ = steady_state(p_bit, q, Inputs(q_pump=q), p)
        except ValueError:
            continue
        omegas.append(input_gain(p, p_choke) / (design.input_scale(p_choke) if design else 1.0))
        thetas.append(p_bit_coefficient(p, q) - a_m)
    return Envelope(min(omegas), max(omegas), min(thetas), max(thetas), len(omegas))


def envelope_condition_9(params: L1Params, actuator_zeta: float | None = None
                         ) -> tuple[Envelope, list[DesignPoint]]:
    """Condition (9) of an L1 design over the plant envelope (``mpd-l1-check``'s second
    table): at the envelope's two extreme ω and at ω_0, with L = max |θ| of the envelope and
    C(s) built on the plant's actuator F(s) (the nominal one, or with damping
    ``actuator_zeta``), not on the design's model of it."""
    env = envelope(params.a_m, design=params)
    plant = nominal.plant_params()
    zeta = plant.actuator_zeta if actuator_zeta is None else actuator_zeta
    return env, condition_9(params, (env.omega_min, params.omega_0, env.omega_max),
                            L=env.theta_bound, actuator=(plant.actuator_wn, zeta))


@dataclass(frozen=True)
class StepResponse:
    """Open-loop step of the choke opening: static gain and dominant time constant."""

    p_bit: float  #: operating point (bar)
    u_c: float  #: equilibrium opening there
    gain: float  #: K = Δp_bit/Δu_c at steady state (bar per opening)
    tau_1: float  #: time to 63 % of the final change (s)

    @property
    def integrator_gain(self) -> float:
        """k' = K/τ_1 (bar/s per opening), the slope of the lag-dominant response."""
        return self.gain / self.tau_1


def pi_plant_step(p_bit: float = 340.0, du: float = -0.01, seconds: float = 1500.0,
                  params: PlantParams | None = None, inputs: Inputs | None = None
                  ) -> StepResponse:
    """Step the nominal plant's opening by du from its equilibrium at p_bit (bar)."""
    params, inputs = params or nominal.plant_params(), inputs or nominal.inputs()
    state = Plant.equilibrium(p_bit, params, inputs)
    plant = Plant(params, inputs, state=state)
    plant.set_command(state.z_c + du)
    p = np.empty(int(round(seconds / plant.dt)) + 1)
    for k in range(len(p)):
        p[k] = plant.p_bit
        plant.step()
    change = p - p_bit
    t63 = float(np.argmax(change / change[-1] >= 1.0 - math.exp(-1.0))) * plant.dt
    return StepResponse(p_bit, state.z_c, float(change[-1] / du), t63)


def simc_pi(step: StepResponse, tau_c: float, theta: float) -> tuple[float, float]:
    """SIMC PI gains (k_p in opening per bar, T_i in s) for closed-loop time constant τ_c.

    Lag-dominant rule (Skogestad 2003): k_p = 1/(k' (τ_c + θ)), T_i = min(τ_1, 4 (τ_c + θ))
    with k' = K/τ_1 and the effective delay θ (s).
    """
    kp = 1.0 / (step.integrator_gain * (tau_c + theta))
    return kp, min(step.tau_1, 4.0 * (tau_c + theta))
