"""The PI baseline: gains' signs, shared limits, anti-windup, bumpless start, runtime switch."""

import math

import numpy as np
import pytest
from mpd_l1_controller.pi import PIController, PIParams
from mpd_l1_controller.runtime import MODE_L1, MODE_PI, ControllerRuntime


def test_invalid_gains_are_refused():
    with pytest.raises(ValueError, match="pi_kp must be negative"):
        PIParams(kp=0.01)
    with pytest.raises(ValueError, match="pi_ti must be positive"):
        PIParams(ti=0.0)


def test_reset_is_bumpless_and_the_loop_acts_on_the_error():
    pi = PIController(PIParams(), 0.05)
    pi.reset(340.0, 0.316, 340.0)
    out = pi.step(340.0, 340.0)
    assert out.u_c == 0.316 and not out.saturated  # no error, no move
    assert all(math.isnan(v) for v in out[3:])  # the L1 fields carry NaN
    assert pi.step(341.0, 340.0).u_c > 0.316  # too high: open the choke


def test_saturation_rate_limit_and_no_windup():
    p = PIParams(rate_limit=0.2)
    pi = PIController(p, 0.05)
    pi.reset(320.0, 0.36, 340.0)
    u_i = pi.u_i  # 0.36 - k_p (340 - 320): bumpless at the standing error
    prev = 0.36
    for _ in range(1200):  # an impossible set-point for 60 s: closed, integral held
        o = pi.step(320.0, 600.0)
        assert p.u_min <= o.u_c <= p.u_max and abs(o.u_c - prev) <= 0.2 * 0.05 + 1e-12
        prev = o.u_c
    assert o.u_c == 0.0 and o.saturated
    assert pi.u_i == u_i  # the limits cut every command: the integral never wound up
    steps = 0
    while pi.step(320.0, 300.0).u_c == 0.0:  # the set-point comes back below the pressure
        steps += 1
    assert steps <= 2  # leaves saturation at once: nothing to unwind


def test_scalar_and_batch_steps_agree():
    pi = PIController(PIParams(), 0.05)
    batch = PIController(PIParams(), 0.05)
    p = np.array([318.0, 320.0, 339.0])
    pi_runs = []
    for p0 in p:
        pi.reset(p0, 0.36, 340.0)
        pi_runs.append([pi.step(p0 + 0.01 * k, 340.0).u_c for k in range(200)])
    batch.reset(p, np.full(3, 0.36), 340.0)
    batch_runs = [batch.step(p + 0.01 * k, 340.0).u_c for k in range(200)]
    np.testing.assert_array_equal(np.array(batch_runs).T, np.array(pi_runs))


def test_runtime_selects_and_switches_bumplessly():
    rt = ControllerRuntime({"controller_type": "pi"})
    p_choke = 92.483  # bar, for the L1's default input_scaling: sqrt_dp
    assert isinstance(rt.controller, PIController)
    assert rt.process(0.0, 340.0, None, 0.316, p_choke).command.mode == MODE_PI
    for k in range(1, 20):
        rt.process(0.05 * k, 340.0, None, 0.0, p_choke)
    rt.set_parameter("controller_type", "l1")
    cmd = rt.process(1.0, 340.0, None, 0.0, p_choke).command
    assert cmd.mode == MODE_L1 and cmd.u_c == pytest.approx(0.316, abs=1e-3)
    rt.set_parameter("controller_type", "pi")
    cmd = rt.process(1.05, 340.0, None, 0.0, p_choke).command
    assert cmd.mode == MODE_PI and cmd.u_c == pytest.approx(0.316, abs=1e-3)
    with pytest.raises(ValueError, match="above its maximum"):
        rt.set_parameter("pi_kp", 0.1)


def test_loading_a_state_vector_continues_the_run_exactly():
    # the linearised loop (mpd_rig.analysis.linear_loop) sets the PI's state this way
    T = 0.05
    a = PIController(PIParams(), T)
    a.reset(331.0, 0.42, 340.0)
    p_fb = 331.0 + 0.1 * np.arange(60)
    for k in range(20):
        a.step(p_fb[k], 340.0)
    b = PIController(PIParams(), T)  # never reset: the state vector is the whole state
    b.load_state_vector(np.array(a.state_vector()))
    assert b.initialised is True and b.state_vector() == a.state_vector()
    for k in range(20, 60):
        assert b.step(p_fb[k], 340.0) == a.step(p_fb[k], 340.0), k
