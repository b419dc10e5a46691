"""What the L1's adaptation must show on the offline rig: how far ω̂ moves
toward a plugged choke's input gain, and how the lumped estimate θ̂ p̄_bit + σ̂ sizes a
reservoir-flow step against eq. (7); and how far the choke travels in answer to that step.
Used by the tests, ``bench_l1_designs`` and ``search_l1_designs``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from mpd_common.scenario import parse_scenario
from mpd_l1_controller.runtime import ControllerRuntime

from ..offline import nominal
from ..offline.simulation import simulate
from ..scenarios import get_scenario
from .envelope import input_gain

T_PLUG, WINDOW = 100.0, 120.0  #: plugging time and the window ω̂ is given (s)


def plugging_fraction(controller: Mapping[str, object]) -> float:
    """How far ω̂ moves toward the plant's new input gain (eq. 8 at the operating point, per
    unit of the design's input) in 120 s after a live choke plugging (K_c −30 %) at a steady
    340 bar: 0 not at all, 1 all the way."""
    plugged = nominal.plant_params().replace(K_c=0.7 * nominal.plant_params().K_c)
    scenario = parse_scenario(f"""
name: plugging
description: choke plugging at a steady 340 bar
duration: {T_PLUG + WINDOW}
initial: {{estimator: {{telemetry_correction: false}}, controller: {{r: 340.0}}}}
events: [{{t: {T_PLUG}, node: plant, parameter: K_c, value: {plugged.K_c}}}]
""")
    res = simulate(scenario, {"controller": dict(controller)})
    t = res["t"]
    before = int(np.searchsorted(t, T_PLUG - 1e-9)) - 1  # the last sample before the plugging
    p_choke = float(res["p_choke"][before])
    design = ControllerRuntime(dict(controller)).controller.params
    # per unit of the design's input: the opening, or v = s z_c (input_scaling: sqrt_dp)
    target = input_gain(plugged, p_choke) / design.input_scale(p_choke)
    w0, w1 = res["omega_hat"][before], res["omega_hat"][-1]
    return float((w1 - w0) / (target - w0))


class ReservoirStep(NamedTuple):
    """What one run of a reservoir-flow scenario (``kick``, ``loss``) shows."""

    lumped_ratio: float  #: change of θ̂ p̄_bit + σ̂ over the change eq. (7) gives (1: right)
    lowest: float  #: lowest commanded opening in the window after the step
    highest: float  #: highest commanded opening there


def reservoir_step(name: str, controller: Mapping[str, object], window: float = 15.0
                   ) -> ReservoirStep:
    """One run of scenario ``name`` (``kick``, ``loss``): the lumped ratio, and how far the
    choke travels in the ``window`` s after the step (how hard the controller answers it).

    The ratio is the change of θ̂ p̄_bit + σ̂ between the steady states before the step and
    before it ends, over the change eq. (7) gives: at a steady state θ p + σ = −a_m p − ω z_c
    with ω = φ K_c sqrt(p_choke − p_0) (1 s means, ending one sample before each event)."""
    scenario = get_scenario(name)
    res = simulate(scenario, {"controller": dict(controller)})
    t, plant = res["t"], nominal.plant_params()
    omega = np.array([input_gain(plant, pc) for pc in res["p_choke"]])
    a_m = ControllerRuntime(dict(controller)).controller.params.a_m
    truth = -a_m * res["p_bit"] - omega * res["z_c"]
    est = res["theta_hat"] * res["p_bit_est"] + res["sigma_hat"]
    t1, t2 = (e.t - 0.05 for e in scenario.events)

    def change(x):
        return (np.mean(x[(t > t2 - 1.0) & (t <= t2)]) - np.mean(x[(t > t1 - 1.0) & (t <= t1)]))

    t0 = scenario.events[0].t
    after = (t >= t0) & (t < t0 + window)
    return ReservoirStep(float(change(est) / change(truth)), float(res["u_c"][after].min()),
                         float(res["u_c"][after].max()))


def lumped_ratio(name: str, controller: Mapping[str, object]) -> float:
    """:attr:`ReservoirStep.lumped_ratio` of scenario ``name``."""
    return reservoir_step(name, controller).lumped_ratio
