"""The PI baseline on the offline rig: its tuning rule, and the set-point on the nominal plant."""

import numpy as np
import pytest
from mpd_l1_controller.pi import PIParams
from mpd_rig.analysis.paper_claims import settle_time
from mpd_rig.design.envelope import pi_plant_step, simc_pi
from mpd_rig.scenarios import get_scenario

THETA = 1.4 + 0.025  # actuator 2 zeta / wn + half the control period (s)
TAU_C = 3.0  # closed-loop time constant of the SIMC rule (s)


def test_shipped_gains_follow_the_simc_rule_on_the_nominal_step():
    step = pi_plant_step()
    assert step.gain == pytest.approx(-607.4, abs=0.5)  # bar per opening at 340 bar
    assert step.tau_1 == pytest.approx(124.9, abs=0.5)  # s, 63 % of the final change
    kp, ti = simc_pi(step, TAU_C, THETA)
    assert PIParams().kp == pytest.approx(kp, rel=0.01)
    assert PIParams().ti == pytest.approx(ti, rel=0.01)


def test_pi_reaches_340_on_the_nominal_plant(offline):
    res = offline.run("pi_integrated")
    t, p = res["t"], res["p_bit"]
    assert np.all(res["mode"] == 3.0)  # MODE_PI throughout
    assert 13.0 < settle_time(t, p, 340.0, 1.0) < 15.0  # 14.5 s; physics allow about 13 s
    assert p.max() - 340.0 < 0.5  # 0.32 bar overshoot
    assert np.max(np.abs(p[t >= 60.0] - 340.0)) < 0.1
    assert np.all((res["u_c"] >= 0.0) & (res["u_c"] <= 1.0))
    assert np.all(np.isnan(res["omega_hat"]))  # no L1 state with PI


def test_live_switch_between_l1_and_pi_is_bumpless():
    scenario = get_scenario("paper_integrated")
    scenario = type(scenario)(**{**scenario.__dict__, "duration": 80.0, "events": ()})
    from mpd_rig.offline.simulation import Rig

    rig = Rig(scenario)
    rig.controller.schedule.add(60.0, "controller", "controller_type", "pi", source="test")
    res = rig.run()
    t, u, p = res["t"], res["u_c"], res["p_bit"]
    i = np.searchsorted(t, 60.0)
    assert res["mode"][i - 1] == 0.0 and res["mode"][i] == 3.0
    assert abs(u[i] - u[i - 1]) < 1e-3  # no jump in the command at the switch
    assert np.max(np.abs(p[t >= 60.0] - 340.0)) < 0.05
