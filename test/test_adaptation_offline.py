"""Each adaptation channel of the L1 controller earns its place on the offline rig: frozen,
a stated scenario gets measurably worse (IAE at least 5 % higher). Measured on the design
``aggressive_9`` (the loop gain at which these mechanisms were measured, docs/model.md), the
others named where they are compared."""

import functools

import numpy as np
import pytest
from mpd_l1_controller.designs import design_values
from mpd_l1_controller.params import GENTLE_DESIGN, PAPER_DESIGN, L1Params
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario

#: a stiff annulus (β_a +30 %, F_a −30 %): a plant the adaptation must work for
STIFF = {"beta_a": 14000.0 * 1.3, "F_a": 20800.0 * 0.7}
#: the stiff annulus with a 30 % larger choke (K_c): input gain 1.69 times ω_0 (−8.4 bar/s)
STRONG = STIFF | {"K_c": 4.63e-3 * 1.3}
PLANTS = {"nominal": {}, "stiff": STIFF, "strong": STRONG}
#: the design these tests measure (also where the scenario names another: the delay ones)
FAST = {"design": "aggressive_9"}


@functools.cache
def _iae(name: str, frozen: str = "", plant: str = "nominal") -> float:
    controller = FAST | ({frozen: 0.0} if frozen else {})
    res = simulate(get_scenario(name), {"controller": controller, "plant": PLANTS[plant]})
    return float(np.trapezoid(np.abs(res["p_bit"] - res["r"]), res["t"]))


@pytest.mark.slow
def test_frozen_omega_compensates_the_delay_worse_where_the_input_gain_is_off():
    # ω̂ carries the Smith-predictor correction ω̂ (u(t) − u(t − τ_0)) of Remark 2: where the
    # plant's input gain is far off ω_0 (1.69 x) a frozen ω̂ leaves it wrong and the 1 s
    # delay is no longer compensated (measured: 5.7 times the IAE; stiff annulus alone +1 %)
    frozen = _iae("paper_delay_compensated", "gamma_omega", plant="strong")
    assert frozen > 1.5 * _iae("paper_delay_compensated", plant="strong")


@pytest.mark.slow
@pytest.mark.parametrize("frozen", ["gamma_theta", "gamma_sigma"])
@pytest.mark.parametrize("name", ["kick", "loss"])
def test_frozen_theta_or_sigma_rejects_a_reservoir_flow_worse(name, frozen):
    # where the input gain is 1.69 times ω_0 both channels carry the rejection (measured: kick
    # 10.0 / 2.3 times the IAE with θ̂ / σ̂ frozen, loss 1.36 / 1.25). On the stiff annulus
    # alone either one suffices (within 5 %), and on the nominal plant a frozen σ̂ rejects a
    # kick or a loss with 20 % less IAE: θ̂ p̄ alone is then the slower, smoother estimate
    assert _iae(name, frozen, plant="strong") > 1.2 * _iae(name, plant="strong")


@pytest.mark.slow
@pytest.mark.parametrize(("a_r", "largest"), [(-0.25, 0.85), (-0.4, None)])
def test_reference_trajectory_pole_trades_speed_for_overshoot_on_downward_steps(a_r, largest):
    # gentle (aggressive_9 overshoots 0.09 bar at its a_r = -0.396, test below)
    from mpd_rig.analysis.kpi import compute_kpis

    scenario = get_scenario("setpoint_steps")
    data = simulate(scenario, {"controller": GENTLE_DESIGN | {"a_r": a_r}}).data
    steps = compute_kpis(data, [e.t for e in scenario.events]).steps
    worst = max(s.overshoot for s in steps if s.step < 0)
    if largest is None:
        assert worst > 1.5  # a faster trajectory overshoots a 10 bar downward step by 2 bar
    else:
        assert worst <= largest


#: the paper's structure as printed (u_c in (10)-(12), D(s) = 1/s), the design ``paper``
PAPER = PAPER_DESIGN


@pytest.mark.slow
def test_omega_learns_a_choke_plugging_only_with_the_actuator_model_in_the_predictor(offline):
    # aggressive_9 (F̂ u_c in the predictor, Γ_ω = 13): 26.5 % in 120 s (measured; gentle
    # 16.1 %); the paper's command-fed predictor learns the actuator lag instead: 3.1 %
    assert offline.plugging_fraction(**FAST) >= 0.2
    assert offline.plugging_fraction(**GENTLE_DESIGN) >= 0.1
    assert offline.plugging_fraction(**PAPER) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("name", ["kick", "loss"])
def test_the_lumped_estimate_sizes_a_reservoir_flow_with_the_actuator_model(name, offline):
    def lumped_ratio(name, controller):
        return offline.reservoir_step(name, **controller).lumped_ratio

    # eq. (7) at the two steady states; aggressive_9: kick 0.94, loss 0.97 (measured); the
    # paper's command-fed predictor: kick 1.40, loss 1.03
    assert abs(lumped_ratio(name, FAST) - 1.0) <= 0.1
    # aggressive_9 strokes the choke on them: without the hold of ω̂ at a limit, ω̂ learns
    # the limit and the lumped estimate misses (measured: kick 1.45, loss 0.03)
    assert abs(lumped_ratio(name, FAST | {"hold_omega_limited": False}) - 1.0) > 0.4
    # GENTLE_DESIGN never reaches a command limit here: holding ω̂ changes nothing
    gentle = lumped_ratio(name, GENTLE_DESIGN)
    assert abs(gentle - 1.0) <= 0.2
    assert lumped_ratio(name, GENTLE_DESIGN | {"hold_omega_limited": True}) == gentle
    if name == "kick":
        assert lumped_ratio(name, PAPER) > 1.3


@pytest.mark.slow
def test_aggressive_9_keeps_the_step_and_the_delay_claims(offline):
    from mpd_rig.analysis.kpi import compute_kpis
    from mpd_rig.analysis.paper_claims import check, settle_time

    res = offline.run("paper_integrated", **FAST)
    assert settle_time(res["t"], res["p_bit"], 340.0, 1.0) <= 15.0  # measured 14.84 s
    assert res["p_bit"].max() - 340.0 <= 0.5  # measured 0.055 bar
    for name in ("paper_delay_unmodified", "paper_delay_compensated"):
        data = offline.run(name, **FAST)
        assert all(c.holds for c in check(name, data)), name
    scenario = get_scenario("setpoint_steps")
    data = offline.run("setpoint_steps", **FAST)
    assert max(s.overshoot for s in compute_kpis(data, [e.t for e in scenario.events]).steps) \
        <= 0.2  # measured 0.088 bar (gentle: 0.79 bar, 330 -> 320 bar)


def test_aggressive_9_keeps_the_sampled_loop_poles():
    from mpd_rig.analysis.linear_loop import loop_poles

    design = L1Params(**design_values("aggressive_9"))
    # measured: 0.98903 (0.09 rad/s), 1.00649 (0.74 rad/s, unstable), 0.99669 (2.63 rad/s)
    assert loop_poles(design, 0.0).radius < 0.993
    assert loop_poles(design, 1.0).radius > 1.001  # the paper's claim is still exercised
    assert loop_poles(design.replace(tau_0=0.9), 1.0).radius < 0.997
