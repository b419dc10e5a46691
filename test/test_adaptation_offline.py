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
