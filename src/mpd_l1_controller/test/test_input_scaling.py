"""input_scaling: sqrt_dp. The L1 works on v = s z_c, s = sqrt(max(p_choke − p_0, dp_min)/dp_ref),
and sends z_c = v/s: at a drop of 4 dp_ref (s = 2) it must act as the opening design whose input
gain is twice as large (k/2, ω·2, Γ_ω·4), command for command; at the reference drop it is the
opening design; a batch of runs with per-run p_choke equals the single runs. The designs are
GENTLE_DESIGN's gains (the opening design unless input_scaling is set), so that both inputs are
compared with the same gains whatever the default."""

import math

import numpy as np
import pytest
from mpd_l1_controller.controller import L1Controller
from mpd_l1_controller.input_scaling import input_scale
from mpd_l1_controller.params import GENTLE_DESIGN, L1Params
from mpd_l1_controller.runtime import MODE_HOLD, MODE_L1, ControllerRuntime

T = 0.05
DP_REF = 91.483


def _params(**changes) -> L1Params:
    """GENTLE_DESIGN (input_scaling: opening) with changes."""
    return L1Params(**(GENTLE_DESIGN | changes))


def _run(params: L1Params, p_choke, n: int = 400):
    """Commands and ω̂ of a controller fed a wandering p_bit and a set-point step."""
    ctl = L1Controller(params, T)
    ctl.reset(331.0, 0.3, 331.0, p_choke)
    u, w = [], []
    for k in range(n):
        p_fb = 331.0 + 3.0 * math.sin(0.05 * k) + 0.4 * math.cos(0.37 * k)
        out = ctl.step(p_fb, 331.0 if k < 40 else 336.0, p_choke)
        u.append(out.u_c)
        w.append(out.omega_hat)
    return np.array(u), np.array(w)


def test_the_scale_of_the_choke_drop():
    assert input_scale(1.0 + DP_REF, 1.0, DP_REF, 1.0) == 1.0
    assert input_scale(1.0 + 4.0 * DP_REF, 1.0, DP_REF, 1.0) == pytest.approx(2.0, rel=1e-15)
    # no drop (pump off): the floor dp_min keeps s > 0
    assert input_scale(0.5, 1.0, DP_REF, 2.0) == pytest.approx(math.sqrt(2.0 / DP_REF))
    batch = input_scale(np.array([1.0 + DP_REF, 0.0]), 1.0, DP_REF, 1.0)
    np.testing.assert_array_equal(batch, [1.0, math.sqrt(1.0 / DP_REF)])


@pytest.mark.parametrize("design", [{}, {"lead_tau": 0.0, "predictor_input": "command",
                                         "predictor_gain": 0.0, "tau_0": 0.1}])
def test_at_a_drop_of_four_dp_ref_it_is_the_opening_design_with_twice_the_gain(design):
    scaled = _params(input_scaling="sqrt_dp", rate_limit=0.2, **design)
    u_v, w_v = _run(scaled, 1.0 + 4.0 * DP_REF)
    s = 2.0  # v = 2 z_c: ω per opening doubles, k per opening halves, (11a)'s regressor halves
    opening = _params(rate_limit=0.2, k=scaled.k / s, omega_0=scaled.omega_0 * s,
                       omega_min=scaled.omega_min * s, omega_max=scaled.omega_max * s,
                       gamma_omega=scaled.gamma_omega * s * s, **design)
    u_z, w_z = _run(opening, None)
    assert np.ptp(u_v) > 0.05 and np.ptp(w_v) > 0.05  # the law moves and adapts ω̂
    np.testing.assert_allclose(u_v, u_z, rtol=0, atol=1e-9)
    np.testing.assert_allclose(w_v * s, w_z, rtol=1e-9)
    # and it is not the opening design with the same gains
    assert np.max(np.abs(u_v - _run(_params(rate_limit=0.2, **design), None)[0])) > 0.01


def test_at_the_reference_drop_it_is_the_opening_design():
    u_v, w_v = _run(_params(input_scaling="sqrt_dp"), 1.0 + DP_REF)
    u_z, w_z = _run(_params(), None)
    np.testing.assert_array_equal(u_v, u_z)
    np.testing.assert_array_equal(w_v, w_z)


@pytest.mark.parametrize("r, z_final, saturated", [(335.0, 0.8044, False), (330.0, 1.0, True)])
def test_the_command_is_v_over_s_limited_as_an_opening(r, z_final, saturated):
    # adaptation frozen, no prefilter: v settles where ω_0 v + σ_0 = k_g r, v_0 + 0.15 (r − 340)
    # / ω_0; at s = 0.25 the opening z_c = v/s is four times v (limited to u_max = 1)
    params = _params(input_scaling="sqrt_dp", a_r=0.0, gamma_omega=0.0, gamma_theta=0.0,
                      gamma_sigma=0.0)
    p_choke = 1.0 + DP_REF / 16.0
    ctl = L1Controller(params, T)
    ctl.reset(340.0, 0.2, 340.0, p_choke)
    outs = [ctl.step(340.0, r, p_choke) for _ in range(1200)]
    v_final = 0.2 * 0.25 + 0.15 * (r - 340.0) / params.omega_0
    assert outs[-1].u_c == pytest.approx(min(v_final / 0.25, 1.0), abs=2e-3)
    assert outs[-1].u_c == pytest.approx(z_final, abs=2e-3)
    assert bool(outs[-1].saturated) is saturated
    assert max(abs(b.u_c - a.u_c) for a, b in zip(outs[:-1], outs[1:], strict=True)) <= (
        params.rate_limit * T)


def test_a_batch_with_per_run_choke_pressures_equals_the_single_runs():
    p_chokes = np.array([40.0, 92.483, 150.0])
    params = _params(input_scaling="sqrt_dp", tau_0=np.array([0.0, 0.1, 0.3]))
    ctl = L1Controller(params, T)
    ctl.reset(np.full(3, 331.0), 0.3, 331.0, p_chokes)
    singles = [L1Controller(_params(input_scaling="sqrt_dp", tau_0=tau), T)
               for tau in (0.0, 0.1, 0.3)]
    for one, pc in zip(singles, p_chokes, strict=True):
        one.reset(331.0, 0.3, 331.0, float(pc))
    for k in range(200):
        p_fb = 331.0 + 3.0 * math.sin(0.05 * k)
        batch = ctl.step(np.full(3, p_fb), 336.0, p_chokes)
        for i, one in enumerate(singles):
            out = one.step(p_fb, 336.0, float(p_chokes[i]))
            assert batch.u_c[i] == out.u_c and batch.omega_hat[i] == out.omega_hat


def test_without_a_usable_choke_pressure_the_runtime_holds():
    rt = ControllerRuntime(GENTLE_DESIGN | {"input_scaling": "sqrt_dp"})
    assert rt.needs_choke
    assert rt.process(0.0, 330.0, None, 0.3, 92.0).command.mode == MODE_L1
    for i, bad in enumerate((None, math.nan, 5000.0)):
        assert rt.process(0.05 * (i + 1), 330.0, None, 0.3, bad).command.mode == MODE_HOLD
    assert "p_choke" in rt.choke_problem(math.nan)
    with pytest.raises(ValueError, match=r"^input_scaling = sqrt_dp needs the measured p_choke$"):
        L1Controller(_params(input_scaling="sqrt_dp"), T).reset(330.0, 0.3, 330.0)
    # the PI and the opening design do not use it
    assert not ControllerRuntime({"controller_type": "pi"}).needs_choke
    assert ControllerRuntime(GENTLE_DESIGN).process(0.0, 330.0, None, 0.3).command.mode == MODE_L1


def test_refusals():
    with pytest.raises(ValueError, match="input_scaling must be one of"):
        _params(input_scaling="flow")
    with pytest.raises(ValueError, match="must be positive"):
        _params(choke_dp_ref=0.0)
    assert _params().input_scale(40.0) == 1.0  # the opening design: v is the opening
    # the sampled-law bound uses the largest scaled input (s at p_choke = p_max)
    assert _params(input_scaling="sqrt_dp").input_max == pytest.approx(
        math.sqrt((500.0 - 1.0) / DP_REF))
