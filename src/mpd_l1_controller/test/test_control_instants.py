"""Control instants on an absolute grid t_0 + n·T, also after feedback gaps and holds."""

import math

import numpy as np
import pytest
from mpd_l1_controller.runtime import MODE_HOLD, MODE_L1, ControllerRuntime

DT = 0.01  # plant sample period (s)
T = 0.05  # control period (s), the default
T0 = 0.003  # first sample, the grid's origin: not a multiple of T
P_CHOKE = 92.483  # measured choke pressure (bar), for the default input_scaling: sqrt_dp


def _feed(rt, k0, k1, p_est=320.0):
    """Samples k0 .. k1 - 1 at T0 + k·DT; the (t, mode) of each command, the sample count."""
    commands = []
    for k in range(k0, k1):
        t = T0 + k * DT
        cmd = rt.process(t, p_est, None, 0.3576, P_CHOKE).command
        if cmd is not None:
            commands.append((t, cmd.mode))
    return commands, k1 - k0


def _assert_on_grid_one_per_period(commands, samples):
    """Every command at a grid point (1e-9), consecutive ones exactly T apart, one per 5."""
    times = [t for t, _ in commands]
    for t in times:
        n = round((t - T0) / T)
        assert t == pytest.approx(T0 + n * T, abs=1e-9)
    np.testing.assert_allclose(np.diff(times), T, rtol=0.0, atol=1e-9)
    assert len(times) == pytest.approx(samples / 5, abs=1)


def test_after_a_gap_commands_resume_on_the_grid_without_a_burst():
    rt = ControllerRuntime()
    before, _ = _feed(rt, 0, 200)
    assert [t for t, _ in before[:3]] == pytest.approx([T0, T0 + T, T0 + 2 * T], abs=1e-9)
    gap = 837  # 8.37 s without process calls (a dropout, a safe hold of the node)
    first, _ = _feed(rt, 200 + gap, 201 + gap)  # T0 + 10.37 s: between grid points
    assert first == []  # not an instant: no late command off the grid
    assert rt.next_control_time() == pytest.approx(T0 + 10.40, abs=1e-9)
    after, samples = _feed(rt, 201 + gap, 401 + gap)
    assert after[0][0] == pytest.approx(T0 + 10.40, abs=1e-9)
    assert all(mode == MODE_L1 for _, mode in after)
    _assert_on_grid_one_per_period(after, samples)
    assert rt.next_control_time() == pytest.approx(after[-1][0] + T, abs=1e-9)


def test_after_invalid_feedback_longer_than_the_timeout_commands_stay_on_the_grid():
    rt = ControllerRuntime()
    _feed(rt, 0, 200)
    held, held_samples = _feed(rt, 200, 437, p_est=math.nan)  # 2.37 s > feedback_timeout
    assert rt.feedback_stale(T0 + 4.36)
    assert all(mode == MODE_HOLD for _, mode in held)
    _assert_on_grid_one_per_period(held, held_samples)
    after, samples = _feed(rt, 437, 637)
    assert all(mode == MODE_L1 for _, mode in after)
    _assert_on_grid_one_per_period(held[-1:] + after, samples + 1)
