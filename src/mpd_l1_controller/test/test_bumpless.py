"""Bumpless transfer at a standing error: PI reset, L1 <-> PI switches, manual -> automatic."""

import math

import numpy as np
import pytest
from mpd_l1_controller.params import GENTLE_DESIGN
from mpd_l1_controller.pi import PIController, PIParams
from mpd_l1_controller.runtime import MODE_L1, MODE_MANUAL, MODE_PI, ControllerRuntime

DT = 0.01  # plant sample period (s)
T_0 = 100.0  # the runtime's first sample (s): a controller taking over a running rig
P_FB, R = 335.0, 340.0  # fed-back pressure below the set-point (bar): e = 5 bar
U0 = 0.199  # opening at the switch
P_CHOKE = 92.483  # measured choke pressure (bar): the drop choke_dp_ref, where v = z_c (sqrt_dp)
#: largest command change across a switch, well below |k_p e| = 0.23 and the rate limit's
#: 0.05 a step: one control step of the L1's own action at this error with GENTLE_DESIGN
#: (−kT(η̂ − k_g r_ref) = 0.0075 through the lead's high-frequency gain 1/(ω_n lead_tau)² =
#: 2.04: 0.015 measured). The default design's own step at 5 bar is the rate limit (its lead's
#: gain is 9.5), which would hide a bump: it is tested at 0.5 bar below (0.016 measured).
BUMP = 0.02
#: the L1 runs of the 5 bar tests: the gains only scale the L1's own action, not the transfer
GENTLE = dict(GENTLE_DESIGN)


def _feed(rt, k0, k1, p_fb=P_FB, z_c=U0):
    """Samples k0 .. k1 - 1 every DT at p̄_bit = p_fb, opening z_c: the commands issued."""
    return [c for k in range(k0, k1)
            if (c := rt.process(T_0 + k * DT, p_fb, None, z_c, P_CHOKE).command) is not None]


def test_pi_reset_at_a_standing_error_continues_from_the_opening():
    p = PIParams(rate_limit=100.0)  # the rate limit must not hide a jump
    T = 0.05
    integral_step = p.kp * T / p.ti  # opening per bar of error
    pi = PIController(p, T)
    pi.reset(P_FB, U0, R)
    assert pi.step(P_FB, R).u_c == pytest.approx(U0 + integral_step * (R - P_FB), abs=1e-12)
    batch = PIController(p, T)
    p_fb, u_c = np.array([335.0, 340.0, 345.0]), np.array([0.199, 0.3, 0.5])
    batch.reset(p_fb, u_c, R)
    np.testing.assert_allclose(batch.step(p_fb, R).u_c, u_c + integral_step * (R - p_fb),
                               atol=1e-12)


@pytest.mark.parametrize("before, after, mode", [("l1", "pi", MODE_PI), ("pi", "l1", MODE_L1)])
def test_switching_the_controller_type_at_a_standing_error_is_bumpless(before, after, mode):
    rt = ControllerRuntime(GENTLE | {"controller_type": before, "r": R})
    last = _feed(rt, 0, 50)[-1]  # 0.5 s closing the choke on the error, still in its travel
    assert 0.05 < last.u_c < 0.95
    rt.set_parameter("controller_type", after)
    cmds = _feed(rt, 50, 250)
    assert all(c.mode == mode for c in cmds)
    assert abs(cmds[0].u_c - last.u_c) < BUMP
    assert cmds[-1].u_c < cmds[0].u_c - BUMP  # p̄_bit < r: it keeps closing


@pytest.mark.parametrize("controller_type, name, factor", [("pi", "pi_kp", 2.0),
                                                           ("pi", "pi_ti", 0.5),
                                                           ("l1", "k", 1.5),
                                                           ("l1", "gamma_sigma", 2.0)])
def test_retuning_at_a_standing_error_is_bumpless(controller_type, name, factor):
    rt = ControllerRuntime(GENTLE | {"controller_type": controller_type, "r": R})
    last = _feed(rt, 0, 50)[-1]
    assert 0.05 < last.u_c < 0.95
    old = float(rt.params[name])
    if name == "pi_kp":  # kept with the old integral, the new k_p would jump by Δk_p·e
        assert abs((factor - 1.0) * old * (R - P_FB)) > 5 * BUMP
    rt.set_parameter(name, factor * old)
    cmds = _feed(rt, 50, 250)
    assert abs(cmds[0].u_c - last.u_c) < BUMP
    assert cmds[-1].u_c < cmds[0].u_c - BUMP  # the retuned loop keeps closing on the error


@pytest.mark.parametrize("controller_type, mode", [("l1", MODE_L1), ("pi", MODE_PI)])
def test_manual_to_automatic_at_a_standing_error_is_bumpless(controller_type, mode):
    rt = ControllerRuntime(GENTLE | {"controller_type": controller_type, "r": R,
                                     "enabled": False, "manual_opening": 0.35})
    _feed(rt, 0, 100, z_c=0.35)
    rt.set_parameter("manual_opening", U0)  # the operator moves the choke by hand
    manual = _feed(rt, 100, 200)
    assert all(c.mode == MODE_MANUAL and c.u_c == U0 for c in manual)
    rt.set_parameter("enabled", True)
    cmds = _feed(rt, 200, 400)
    assert all(c.mode == mode for c in cmds)
    assert abs(cmds[0].u_c - manual[-1].u_c) < BUMP
    assert cmds[-1].u_c < cmds[0].u_c - BUMP


@pytest.mark.parametrize("before, after", [("pi", "l1"), ("l1", "pi"), ("manual", "l1")])
def test_the_default_design_takes_over_bumplessly_at_a_small_standing_error(before, after):
    p_fb = R - 0.5  # its own first step at this error: 0.016, below BUMP and the rate limit
    manual = before == "manual"
    rt = ControllerRuntime({"controller_type": "l1" if manual else before, "r": R,
                            "enabled": not manual, "manual_opening": U0})
    last = _feed(rt, 0, 50, p_fb=p_fb)[-1]
    assert last.u_c > 0.05
    rt.set_parameter("enabled" if manual else "controller_type", True if manual else after)
    cmds = _feed(rt, 50, 250, p_fb=p_fb)
    assert abs(cmds[0].u_c - last.u_c) < BUMP
    assert cmds[-1].u_c < cmds[0].u_c - BUMP / 10  # p̄_bit < r: it keeps closing


@pytest.mark.parametrize("controller_type", ["l1", "pi"])
def test_enabling_before_any_usable_feedback_starts_at_the_measured_opening(controller_type):
    rt = ControllerRuntime(GENTLE | {"controller_type": controller_type, "r": R,
                                     "enabled": False})
    _feed(rt, 0, 100, p_fb=math.nan)  # holds only: no pressure to start from yet
    rt.set_parameter("enabled", True)
    cmds = _feed(rt, 100, 200)
    assert all(math.isfinite(c.u_c) for c in cmds)
    assert abs(cmds[0].u_c - U0) < BUMP


def test_a_pi_steps_on_the_set_point_at_the_rigs_start_only():
    """At t = 0 the rig starts at rest: the standing set-point is a step for the proportional
    term (the SIMC-tuned response of pi_integrated); a start mid-run takes over bumplessly."""
    T = 0.05
    for t_start, first in ((0.0, U0 - PIParams().rate_limit * T), (T_0, U0)):
        rt = ControllerRuntime({"controller_type": "pi", "r": R})
        cmd = rt.process(t_start, P_FB, None, U0).command
        assert cmd.u_c == pytest.approx(first, abs=1e-3)
