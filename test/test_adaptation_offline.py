"""Each adaptation channel of the L1 controller earns its place on the offline rig: frozen,
a stated scenario gets measurably worse (IAE at least 5 % higher)."""

import functools

import numpy as np
import pytest
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import simulate

#: a stiff annulus (β_a +30 %, F_a −30 %): a plant the adaptation must work for
STIFF = {"beta_a": 14000.0 * 1.3, "F_a": 20800.0 * 0.7}


@functools.cache
def _iae(name: str, frozen: str = "", stiff: bool = False) -> float:
    controller = {frozen: 0.0} if frozen else {}
    res = simulate(get_scenario(name), {"controller": controller,
                                        "plant": STIFF if stiff else {}})
    return float(np.trapezoid(np.abs(res["p_bit"] - res["r"]), res["t"]))


def test_frozen_omega_compensates_the_delay_worse_on_a_stiff_annulus():
    # ω̂ carries the Smith-predictor correction ω̂ (u(t) − u(t − τ_0)) of Remark 2: where the
    # plant's input gain is off ω_0 (β_a +30 %) a frozen ω̂ leaves it wrong (measured +16 %)
    frozen = _iae("paper_delay_compensated", "gamma_omega", stiff=True)
    assert frozen > 1.05 * _iae("paper_delay_compensated", stiff=True)


@pytest.mark.parametrize("frozen", ["gamma_theta", "gamma_sigma"])
@pytest.mark.parametrize("name", ["kick", "loss"])
def test_frozen_theta_or_sigma_rejects_a_reservoir_flow_worse(name, frozen):
    # on the stiff annulus half the adaptation rate is lost with either channel (measured:
    # kick x2.5 / x4.0, loss x5.5 / x9.5 IAE)
    assert _iae(name, frozen, stiff=True) > 1.05 * _iae(name, stiff=True)


@pytest.mark.parametrize(("a_r", "largest"), [(-0.2, 0.7), (-0.3, None)])
def test_reference_trajectory_pole_trades_speed_for_overshoot_on_downward_steps(a_r, largest):
    from mpd_rig.kpi import compute_kpis

    scenario = get_scenario("setpoint_steps")
    data = simulate(scenario, {"controller": {"a_r": a_r}}).data
    steps = compute_kpis(data, [e.t for e in scenario.events]).steps
    worst = max(s.overshoot for s in steps if s.step < 0)
    if largest is None:
        assert worst > 1.5  # the faster trajectory overshoots a 10 bar downward step by 2 bar
    else:
        assert worst <= largest


#: the opt-in design that meets issue 10, item 1 (docs/model.md, 'The actuator model in the
#: predictor'): F̂ u_c in (10), (11a) and (12), error feedback k_sp = 0.1, Γ_ω four times 1.157
ACTUATOR_MODEL = {"predictor_input": "actuator_model", "predictor_gain": 0.1,
                  "gamma_omega": 4.63}
T_PLUG, WINDOW = 100.0, 120.0


def _plugging_fraction(controller: dict) -> float:
    """How far ω̂ moves toward the plant's new input gain (eq. 8 at the operating point) in
    120 s after a live choke plugging (K_c −30 %) at a steady 340 bar."""
    from mpd_common.scenario import parse_scenario
    from mpd_rig import nominal
    from mpd_rig.design import input_gain

    plugged = nominal.plant_params().replace(K_c=0.7 * nominal.plant_params().K_c)
    scenario = parse_scenario(f"""
name: plugging
description: choke plugging at a steady 340 bar
duration: {T_PLUG + WINDOW}
initial: {{estimator: {{telemetry_correction: false}}, controller: {{r: 340.0}}}}
events: [{{t: {T_PLUG}, node: plant, parameter: K_c, value: {plugged.K_c}}}]
""")
    res = simulate(scenario, {"controller": controller})
    t = res["t"]
    before = int(np.searchsorted(t, T_PLUG - 1e-9)) - 1  # the last sample before the plugging
    target = input_gain(plugged, float(res["p_choke"][before]))
    w0, w1 = res["omega_hat"][before], res["omega_hat"][-1]
    return float((w1 - w0) / (target - w0))


def _lumped_ratio(name: str, controller: dict) -> float:
    """Change of θ̂ p̄_bit + σ̂ between the steady states before the reservoir-flow step and
    before it ends, over the change eq. (7) gives: at a steady state θ p + σ = −a_m p − ω z_c
    with ω = φ K_c sqrt(p_choke − p_0) (1 s means, ending one sample before each event)."""
    from mpd_rig import nominal
    from mpd_rig.design import input_gain

    scenario = get_scenario(name)
    res = simulate(scenario, {"controller": controller})
    t, plant = res["t"], nominal.plant_params()
    omega = np.array([input_gain(plant, pc) for pc in res["p_choke"]])
    truth = 0.15 * res["p_bit"] - omega * res["z_c"]
    est = res["theta_hat"] * res["p_bit_est"] + res["sigma_hat"]

    def change(x):
        t1, t2 = (e.t - 0.05 for e in scenario.events)
        return (np.mean(x[(t > t2 - 1.0) & (t <= t2)]) - np.mean(x[(t > t1 - 1.0) & (t <= t1)]))

    return float(change(est) / change(truth))


def test_omega_learns_a_choke_plugging_only_with_the_actuator_model_in_the_predictor():
    # the default's ω̂ learns the actuator lag: 3 % in 120 s (measured 3.1 %); with F̂ u_c
    # and Γ_ω x4 16 % (measured 16.3 %)
    assert _plugging_fraction({}) < 0.05
    assert _plugging_fraction(ACTUATOR_MODEL) >= 0.1


@pytest.mark.parametrize("name", ["kick", "loss"])
def test_the_lumped_estimate_sizes_a_reservoir_flow_with_the_actuator_model(name):
    # eq. (7) at the two steady states; the default: kick 1.39, loss 1.02 (measured); with the
    # actuator model 0.93 and 1.03
    assert abs(_lumped_ratio(name, ACTUATOR_MODEL) - 1.0) <= 0.2
    if name == "kick":
        assert _lumped_ratio(name, {}) > 1.3


def test_the_actuator_model_keeps_the_step_and_the_delay_claims():
    from mpd_rig.kpi import compute_kpis
    from mpd_rig.paper_claims import check, settle_time

    res = simulate(get_scenario("paper_integrated"), {"controller": ACTUATOR_MODEL})
    assert settle_time(res["t"], res["p_bit"], 340.0, 1.0) <= 15.5  # measured 14.84 s
    assert res["p_bit"].max() - 340.0 <= 0.5  # measured 0.32 bar
    for name in ("paper_delay_unmodified", "paper_delay_compensated"):
        data = simulate(get_scenario(name), {"controller": ACTUATOR_MODEL}).data
        assert all(c.holds for c in check(name, data)), name
    scenario = get_scenario("setpoint_steps")
    data = simulate(scenario, {"controller": ACTUATOR_MODEL}).data
    assert max(s.overshoot for s in compute_kpis(data, [e.t for e in scenario.events]).steps) \
        <= 0.7  # measured 0.58 bar


def test_the_actuator_model_keeps_the_sampled_loop_poles():
    from mpd_l1_controller.params import L1Params
    from mpd_rig.linear_loop import loop_poles

    design = L1Params(**ACTUATOR_MODEL)
    # measured: 0.99302 (1.88 rad/s), 1.00028 (0.45 rad/s, unstable), 0.99584 (1.87 rad/s)
    assert loop_poles(design, 0.0).radius < 0.995
    assert loop_poles(design, 1.0).radius > 1.0  # the paper's claim is still exercised
    assert loop_poles(design.replace(tau_0=0.9), 1.0).radius < 0.997
