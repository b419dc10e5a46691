"""Condition (9) of the shipped design and of the lead design that meets it (README, 'Gains')."""

import numpy as np
from mpd_l1_controller.design_check import condition_9
from mpd_l1_controller.params import L1Params
from mpd_rig.design import envelope
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import simulate

LEAD = {"lead_tau": 0.3, "k": -0.163}


def _products(params):
    env = envelope(params.a_m)
    points = condition_9(params, (env.omega_min, params.omega_0, env.omega_max),
                         L=env.theta_bound)
    return [p.product for p in points], all(p.satisfied for p in points)


def test_the_shipped_design_does_not_meet_condition_9():
    products, holds = _products(L1Params())
    assert not holds and min(products) > 1.1 and max(products) < 1.7
    assert not all(p.satisfied for p in condition_9(L1Params(), (-8.5, -4.97, -2.4)))  # L = Θ


def test_the_lead_design_meets_condition_9_but_its_sampled_loop_oscillates():
    products, holds = _products(L1Params(**LEAD))
    assert holds and max(products) < 0.96
    res = simulate(get_scenario("paper_integrated"), {"controller": LEAD})
    late = res["t"] >= 50.0
    assert np.ptp(res["p_bit"][late]) > 1.0  # why it is not the default
