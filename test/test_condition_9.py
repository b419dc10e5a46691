"""Condition (9) of aggressive_9 (the design that meets it over the plant envelope), of gentle,
of the paper's structure, and of other designs that meet it (docs/model.md, 'Condition (9)').
The default does not meet (9): its margins come first (test_default_design.py)."""

import numpy as np
import pytest
from mpd_l1_controller.design_check import condition_9
from mpd_l1_controller.designs import (
    AGGRESSIVE_9,
    DESIGNS,
    GENTLE_DESIGN,
    NINE_HOLDS,
    NINE_NOT_REQUIRED,
    NINE_WELL,
    PAPER_DESIGN,
    SCALED_9,
    SEARCH_9,
    resolve,
)
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.runtime import ControllerRuntime
from mpd_rig.analysis.paper_claims import check, settle_time
from mpd_rig.design.adaptation import reservoir_step
from mpd_rig.design.envelope import envelope, envelope_condition_9
from mpd_rig.montecarlo.study import RANGES, bounds_for, draw_plants, metrics, run_batch
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import config_dir, get_scenario, node_parameters

#: the paper's structure with a lead that meets (9) over the plant envelope
PAPER_LEAD = PAPER_DESIGN | {"lead_tau": 0.3, "k": -0.163}
#: gentle with a smaller lead and more gain: meets (9)
GENTLE_LEAD = GENTLE_DESIGN | {"lead_tau": 0.3, "k": -0.18}
#: the scaled input (input_scaling: sqrt_dp) with GENTLE_DESIGN's, a smaller lead and more gain
SCALED = GENTLE_DESIGN | {"input_scaling": "sqrt_dp", "lead_tau": 0.4, "k": -0.15}

#: the Monte Carlo figures below hold with τ_0 = 0.9 τ and the bounds alone over the
#: scenario's 100 s (metrics(..., None)), not with the study's τ_0 = τ (1 + e) and 300 s runs
FORMER = (-0.1, -0.1)


def _products(params):
    _, points = envelope_condition_9(params)
    return [p.product for p in points], all(p.satisfied for p in points)


def test_aggressive_9_meets_condition_9_where_gentle_and_the_paper_do_not():
    # (9) with L = max |θ| of the plant over the envelope, at the well's actuator ζ 0.7 and at
    # the Monte Carlo's extremes 0.5 and 1.0: measured 0.908, and 0.996 at worst
    for zeta in (0.5, None, 1.0):
        points = envelope_condition_9(L1Params(**AGGRESSIVE_9), actuator_zeta=zeta)[1]
        assert all(p.satisfied for p in points) and max(p.product for p in points) < 0.997
    gentle, holds = _products(L1Params(**GENTLE_DESIGN))
    # measured 0.92 / 1.05 / 1.40 at ω = −8.37 / −4.97 / −2.45; the paper's gains 1.20-1.57
    assert not holds and 1.3 < max(gentle) < 1.5 and min(gentle) < 1.0
    paper, _ = _products(L1Params.paper())
    assert max(paper) > 1.5 and min(paper) > 1.1
    # with L = Θ, the bound of θ̂'s projection set (as Theorem 3 asks), (9) is not met
    assert not all(p.satisfied for p in condition_9(L1Params(**AGGRESSIVE_9),
                                                    (-8.5, -4.97, -2.4)))


def test_the_paper_structure_with_a_lead_meets_condition_9_but_its_sampled_loop_oscillates():
    products, holds = _products(L1Params(**PAPER_LEAD))
    assert holds and max(products) < 0.96
    res = simulate(get_scenario("paper_integrated"), {"controller": PAPER_LEAD})
    late = res["t"] >= 50.0
    assert np.ptp(res["p_bit"][late]) > 1.0  # why it is not the default


@pytest.mark.slow
def test_gentle_with_the_gain_of_condition_9_misses_the_robustness_target():
    # more gain through a smaller lead meets (9) (measured 0.90) but, over 200 Monte Carlo
    # plants, passes the paper_integrated bounds on 89 % (aggressive_9: 99.5 %; target 99 %)
    products, holds = _products(L1Params(**GENTLE_LEAD))
    assert holds and max(products) < 0.95
    scenario, bounds = get_scenario("paper_integrated"), bounds_for("paper_integrated")
    plants = draw_plants(200, seed=1, tau_0_error=FORMER)
    passed = {name: float(np.mean(metrics(*run_batch(scenario, plants, "l1", {
        "controller": design}), bounds, None)["ok"])) for name, design in
        (("lead", GENTLE_LEAD), ("aggressive_9", AGGRESSIVE_9))}
    assert passed["lead"] < 0.95 and passed["aggressive_9"] >= 0.99


@pytest.mark.slow
def test_a_design_that_meets_condition_9_and_the_monte_carlo_targets_strokes_the_choke_on_a_kick(
        offline):
    # the search's best: (9) 0.54 / 0.69 / 0.96 over the envelope, +20 bar to ±1 bar in
    # 14.6 s, Monte Carlo pass 99.5 % / 99.5 % and IAE win 69 % / 100 % (N = 1000, seed 1).
    # The loop gain (9) asks for (kω 0.59 1/s at the softest plant, 1.19 at ω_0) answers a
    # kick's 1.5 bar step with the opening stroked between 0 and 1, and ω̂ drifts in the
    # ringing: θ̂ p̄ + σ̂ sizes the kick 1.79 times (target within 20 %; gentle: 1.07).
    # In the search every design that met (9), the poles and the step opened the choke fully
    products, holds = _products(L1Params(**SEARCH_9))
    assert holds and max(products) < 0.97
    res = simulate(get_scenario("paper_integrated"), {"controller": SEARCH_9})
    assert settle_time(res["t"], res["p_bit"], 340.0, 1.0) <= 15.0
    scenario, bounds = get_scenario("paper_integrated"), bounds_for("paper_integrated")
    ok = metrics(*run_batch(scenario, draw_plants(200, seed=1, tau_0_error=FORMER), "l1", {
        "controller": SEARCH_9}), bounds, None)["ok"]
    assert np.mean(ok) >= 0.99
    search = offline.reservoir_step("kick", **SEARCH_9)
    assert (search.lowest, search.highest) == (0.0, 1.0)  # closed and fully open
    assert search.lumped_ratio > 1.3
    # aggressive_9 meets (9) too, and strokes the choke as fully, with the kick sized right
    default = offline.reservoir_step("kick", **AGGRESSIVE_9)
    assert (default.lowest, default.highest) == (0.0, 1.0)
    assert abs(default.lumped_ratio - 1.0) <= 0.2
    gentle = offline.reservoir_step("kick", **GENTLE_DESIGN)  # 0.36-0.70
    assert gentle.lowest > 0.3 and gentle.highest < 0.75
    assert abs(gentle.lumped_ratio - 1.0) <= 0.2


@pytest.mark.slow
def test_the_scaled_input_narrows_the_gain_spread_and_meets_condition_9_but_not_the_kick_target():
    # the opening's gain moves 3.4x over the envelope (with p_choke); v = z_c sqrt(dp/dp_ref)
    # moves only with β_a (±30 %), so one loop gain kω fits every plant
    scaled, _ = envelope_condition_9(L1Params())  # input_scaling sqrt_dp
    assert scaled.omega_max / scaled.omega_min == pytest.approx(0.7 / 1.3, rel=1e-9)
    raw = envelope(-0.15)
    assert raw.omega_min / raw.omega_max > 3.3
    # (9) with L = max |θ| of the plant, at the plant's actuator ζ 0.5, 0.7, 1.0: measured
    # 0.81 / 0.87 / 0.96 scaled; the same gains on the opening 0.96 / 1.04 / 1.14
    for zeta, limit in ((0.5, 0.82), (None, 0.88), (1.0, 0.97)):
        points = envelope_condition_9(L1Params(**SCALED), actuator_zeta=zeta)[1]
        assert all(p.satisfied for p in points) and max(p.product for p in points) < limit
        same = envelope_condition_9(L1Params(**(SCALED | {"input_scaling": "opening"})),
                                    actuator_zeta=zeta)[1]
        assert max(p.product for p in same) > limit + 0.1
    # what it misses (docs/model.md, 'The scaled input'): the step settles in 17.9 s (target
    # 15) and a kick's 1.5 bar step still strokes the choke, ω̂ drifting in the ringing
    res = simulate(get_scenario("paper_integrated"), {"controller": SCALED})
    assert settle_time(res["t"], res["p_bit"], 340.0, 1.0) > 17.0
    kick = reservoir_step("kick", SCALED)
    assert (kick.lowest, kick.highest) == (0.0, 1.0) and kick.lumped_ratio > 1.5


@pytest.mark.slow
def test_aggressive_9_meets_the_step_adaptation_and_delay_targets_with_the_gain_of_omega_hat(
        offline):
    # aggressive_9 is search_l1_designs.py's SCALED_9 (--scaled --damping --hold, then
    # --polish) with Γ_ω raised from 8.38 to 13: +20 bar to ±1 bar in 14.84 s (overshoot
    # 0.055 bar), kick and loss 0.94 / 0.97 of eq. (7), ω̂ 26 % of the way after a plugging,
    # the paper's delay claims. The faster ω̂ is what lifts the Monte Carlo pass rate over 99 %
    # (test_montecarlo.py; SCALED_9: 98.5 %): in the ringing of the least damped actuators ω̂
    # moves to the stiffer annulus's gain sooner.
    assert AGGRESSIVE_9 == SCALED_9 | {"gamma_omega": 13.0}
    fast = {"design": "aggressive_9"}
    res = offline.run("paper_integrated", **fast)
    assert settle_time(res["t"], res["p_bit"], 340.0, 1.0) <= 15.0
    assert max(res["p_bit"] - 340.0) <= 0.5
    for name in ("kick", "loss"):
        assert abs(offline.reservoir_step(name, **fast).lumped_ratio - 1.0) <= 0.1, name
    assert offline.plugging_fraction(**fast) >= 0.2
    for name in ("paper_delay_unmodified", "paper_delay_compensated"):
        claims = check(name, offline.run(name, **fast))
        assert all(c.holds for c in claims), "\n".join(map(str, claims))
    # aggressive_9 passes >= 99 % of these plants (measured 99.4 %); with
    # the slower ω̂ of SCALED_9 fewer do (98.5 %)
    scenario, bounds = get_scenario("paper_integrated"), bounds_for("paper_integrated")
    plants = draw_plants(1000, seed=1, tau_0_error=FORMER)
    ok = metrics(*run_batch(scenario, plants, "l1", {"controller": SCALED_9}), bounds, None)["ok"]
    assert np.mean(ok) < 0.99


def test_each_named_design_states_what_mpd_l1_check_finds_over_the_plant_envelope():
    # what the controller logs at its start (design_check.startup_report) comes from here
    zetas = RANGES["actuator_zeta"][:2]  # mpd-l1-check's Monte Carlo dampings
    path = config_dir() / "controller.yaml"
    for name, d in DESIGNS.items():
        values = resolve([(str(path), node_parameters("controller", path)),
                          ("command line", {"design": name})]).values
        p = ControllerRuntime(values).controller.params  # as mpd-l1-check --design NAME
        at_well = all(pt.satisfied for pt in envelope_condition_9(p)[1])
        damped = all(pt.satisfied for z in zetas
                     for pt in envelope_condition_9(p, actuator_zeta=z)[1])
        found = (NINE_HOLDS if at_well and damped else NINE_WELL if at_well
                 else NINE_NOT_REQUIRED)
        assert d.condition_9 == found, name
