"""||G||_L1 (l1_norm) on its documented grid, and condition (9) ||G||_L1 · L < 1 (design_check)."""

import dataclasses
import math

import numpy as np
import pytest
from mpd_l1_controller.design_check import DesignPoint, condition_9, format_report
from mpd_l1_controller.l1_norm import l1_norm
from mpd_l1_controller.params import L1Params


def _trapezoid_on_the_documented_grid(g, slowest, fastest):
    """∫|g| by the trapezoid rule over 40 time constants of the slowest pole, with the step
    min(horizon / 2e5, 0.02 / fastest) (the grid of l1_norm), g the exact impulse response."""
    horizon = 40.0 / slowest
    h = min(horizon / 2e5, 0.02 / fastest)
    t = h * np.arange(int(np.ceil(horizon / h)) + 1)
    return float(np.trapezoid(np.abs(g(t)), dx=h))


def test_l1_norm_is_the_trapezoid_integral_on_a_grid_set_by_the_horizon():
    # one slow pole: the step is horizon / 2e5
    value = l1_norm([1.0], [1.0, 2.0])
    expected = _trapezoid_on_the_documented_grid(lambda t: np.exp(-2.0 * t), 2.0, 2.0)
    assert value == pytest.approx(expected, rel=1e-11)
    assert value == pytest.approx(0.5, rel=1e-8)


def test_l1_norm_grid_resolves_the_fastest_pole():
    # poles -1 and -200: the step is 0.02 / 200; a non-negative response, norm = DC gain
    value = l1_norm([1.0], np.polymul([1.0, 1.0], [1.0, 200.0]))
    expected = _trapezoid_on_the_documented_grid(
        lambda t: (np.exp(-t) - np.exp(-200.0 * t)) / 199.0, 1.0, 200.0)
    assert value == pytest.approx(expected, rel=1e-10)
    assert value == pytest.approx(1.0 / 200.0, rel=1e-6)


def test_l1_norm_of_a_sign_changing_response_with_padded_coefficients():
    # s / ((s + 1)(s + 2)): g = 2e^{-2t} − e^{-t} changes sign at ln 2; ∫|g| = 1/4 + 1/4
    assert l1_norm([1.0, 0.0], [1.0, 3.0, 2.0]) == pytest.approx(0.5, rel=1e-6)
    # leading zeros are no degree: the same functions written with them
    assert l1_norm([0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 3.0, 2.0]) == pytest.approx(0.5, rel=1e-6)
    assert l1_norm(6.0, [1.0, 5.0, 6.0]) == pytest.approx(1.0, rel=1e-5)  # a scalar numerator


def test_l1_norm_refuses_a_pole_on_the_imaginary_axis_and_a_proper_function():
    with pytest.raises(ValueError) as info:
        l1_norm([1.0], [1.0, 0.0])  # an integrator
    assert str(info.value) == f"transfer function is not stable: poles {np.roots([1.0, 0.0])}"
    with pytest.raises(ValueError) as info:
        l1_norm([2.0, 1.0, 0.0], [0.0, 1.0, 3.0, 2.0])
    assert str(info.value) == ("l1_norm needs a strictly proper transfer function "
                               "(numerator degree 2, denominator 2)")


def test_l1_norm_refuses_a_pole_too_near_the_imaginary_axis_instead_of_exhausting_memory():
    # s² + 2·1e-7·s + 1: a lightly damped pair, 40/1e-7 s of horizon at 0.02 s steps (2e10
    # points, 160 GB as one array): refused at once with the figures
    with pytest.raises(ValueError) as info:
        l1_norm([1.0], [1.0, 2e-7, 1.0])
    assert str(info.value) == ("transfer function too close to the stability boundary for its "
                               "L1 norm: its slowest pole decays at 1e-07 1/s and its fastest is "
                               "1 rad/s, 2e+10 samples needed (limit 2e+07)")


def test_l1_norm_takes_a_grid_of_exactly_the_limit(monkeypatch):
    # 1/(s + 2): 200 001 grid points; with that as the limit it is still computed, one less
    # and it is refused
    from mpd_l1_controller import l1_norm as module

    monkeypatch.setattr(module, "MAX_SAMPLES", 200_001)
    assert l1_norm([1.0], [1.0, 2.0]) == pytest.approx(0.5, rel=1e-8)
    monkeypatch.setattr(module, "MAX_SAMPLES", 200_000)
    with pytest.raises(ValueError, match=r"2e\+05 samples needed \(limit 2e\+05\)"):
        l1_norm([1.0], [1.0, 2.0])


def test_l1_norm_of_a_lightly_damped_pair_summed_block_by_block():
    # 1/(s² + 2ζs + 1), ζ = 0.01: ∫|g| = coth(πζ / (2 sqrt(1 − ζ²))), 2e5 points in 200 blocks
    zeta = 0.01
    expected = 1.0 / math.tanh(math.pi * zeta / (2.0 * math.sqrt(1.0 - zeta ** 2)))
    assert l1_norm([1.0], [1.0, 2.0 * zeta, 1.0]) == pytest.approx(expected, rel=1e-6)


def test_condition_9_at_the_stability_boundary_of_c_is_not_met():
    # D = 1/s and F with ζ = 0.7, wn = 1: C is stable for kω < 1.4; just inside, its norm is
    # unbounded for the grid, and the point is reported as not met (not a crash)
    params = L1Params.paper(k=-1.4 / 4.97 * (1 - 1e-9), design_actuator_wn=1.0,
                      design_actuator_zeta=0.7)
    (point,) = condition_9(params, [-4.97], 0.3)
    assert point.c_stable and math.isinf(point.g_norm) and not point.satisfied


@pytest.mark.parametrize("lead_tau", [0.0, 0.6])
def test_condition_9_evaluates_the_l1_norms_of_c_and_g(lead_tau):
    wn, zeta, k, a_m = 1.6, 0.45, -0.05, -0.3
    params = L1Params.paper(lead_tau=lead_tau, design_actuator_wn=wn, design_actuator_zeta=zeta,
                      k=k, a_m=a_m, theta_min=-0.2, theta_max=0.35)
    omegas = [-2.5, -6.0]
    points = condition_9(params, omegas)
    assert [p.omega for p in points] == omegas
    for p, omega in zip(points, omegas, strict=True):
        kw = k * omega
        # 1/(F D) = P(s): s d_F(s) / wn² without the lead, s (τs + 1)² with it
        if lead_tau > 0.0:
            loop = [lead_tau ** 2, 2.0 * lead_tau, 1.0, 0.0]
        else:
            loop = [1.0 / wn ** 2, 2.0 * zeta / wn, 1.0, 0.0]
        c_den = loop[:3] + [kw]
        assert p.k_omega == kw and p.c_stable and p.L == 0.35  # L = Θ = max |θ bound|
        assert p.c_norm == pytest.approx(l1_norm([kw], c_den), rel=1e-9)
        g = l1_norm(loop, np.polymul(c_den, [1.0, -a_m]))
        assert p.g_norm == pytest.approx(g, rel=1e-9)
        assert p.product == pytest.approx(0.35 * g, rel=1e-12)
    explicit = condition_9(params, omegas, L=0.1)
    assert [p.L for p in explicit] == [0.1, 0.1]


def test_condition_9_without_input_gain_has_an_unstable_c():
    # ω = 0: kω = 0 leaves C(s) with its pole at s = 0, on the stability boundary
    (point,) = condition_9(L1Params.paper(), [0.0])
    assert not point.c_stable and not point.satisfied
    assert math.isnan(point.c_norm) and math.isnan(point.g_norm)


def test_condition_9_is_strict_and_needs_a_stable_c():
    assert DesignPoint(-5.0, 0.4, True, 1.0, 1.9, 0.5).satisfied
    assert not DesignPoint(-5.0, 0.4, True, 1.0, 2.0, 0.5).satisfied  # product exactly 1
    assert not DesignPoint(-5.0, 0.4, False, 1.0, 0.5, 0.5).satisfied  # C(s) unstable


def test_the_report_is_a_table_with_one_verdict_per_gain():
    points = [DesignPoint(-2.5, 0.125, True, 1.0312, 1.5, 0.5),
              DesignPoint(-6.0, 0.3, True, 1.2, 2.5, 0.5),
              DesignPoint(0.0, 0.0, False, math.nan, math.nan, 0.5)]
    lines = format_report(points).split("\n")
    assert lines[0] == "L1-norm condition (9): ||G||_L1 * L < 1  (sufficient, not necessary)"
    assert lines[1] == ("   omega  k*omega   ||C||   ||G||      L  ||G||*L  verdict")
    assert lines[2:] == [
        "  -2.500    0.125   1.031   1.500  0.500    0.750  holds",
        "  -6.000    0.300   1.200   2.500  0.500    1.250  not met",
        "   0.000    0.000     nan     nan  0.500      nan  C(s) unstable"]


def test_a_design_point_is_an_immutable_record():
    point = DesignPoint(-5.0, 0.4, True, 1.0, 1.9, 0.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        point.L = 0.1  # a report row: a later change must not alter the verdict printed
    assert point.product == 0.95


def _l1_by_impulse(num, den, horizon=400.0, h=1e-3):
    """∫|g| of num/den from scipy's impulse response on a fine grid (an independent route)."""
    from scipy import signal

    t = np.arange(0.0, horizon, h)
    _, g = signal.impulse(signal.lti(num, den), T=t)
    return float(np.trapezoid(np.abs(g), dx=h))


def test_condition_9_uses_the_plant_actuator_when_it_differs_from_the_design_model():
    # the lead is built on the design's model (ζ 0.5) but the plant's actuator has ζ 0.9:
    # nothing cancels; C(s) is built from the plant's F(s) and the design's D(s)
    wn, k, a_m, tau, omega = 1.0, -0.2, -0.25, 0.3, -4.0
    params = L1Params.paper(lead_tau=tau, design_actuator_wn=wn, design_actuator_zeta=0.5,
                            k=k, a_m=a_m)
    (mismatched,) = condition_9(params, [omega], L=0.3, actuator=(wn, 0.9))
    (matched,) = condition_9(params, [omega], L=0.3)
    f = [wn ** 2], [1.0, 2.0 * 0.9 * wn, wn ** 2]  # plant F(s)
    d = ([1.0, 2.0 * 0.5 * wn, wn ** 2], np.polymul([wn ** 2, 0.0],
                                                   np.polymul([tau, 1.0], [tau, 1.0])))
    n_fd, d_fd = np.polymul(f[0], d[0]), np.polymul(f[1], d[1])  # F D = n/d
    kw = k * omega
    g_num = d_fd  # G = (1 − C)/(s − a_m) = d / ((d + kω n)(s − a_m))
    g_den = np.polymul(np.polyadd(d_fd, kw * n_fd), [1.0, -a_m])
    assert mismatched.g_norm == pytest.approx(_l1_by_impulse(g_num, g_den), rel=2e-3)
    assert mismatched.c_norm == pytest.approx(
        _l1_by_impulse(kw * n_fd, np.polyadd(d_fd, kw * n_fd)), rel=2e-3)
    assert abs(mismatched.g_norm - matched.g_norm) > 0.01 * matched.g_norm
    # and a plant matching the model gives the cancelled loop 1/(s (τs + 1)²)
    (same,) = condition_9(params, [omega], L=0.3, actuator=(wn, 0.5))
    assert same.g_norm == pytest.approx(matched.g_norm, rel=1e-9)
    assert same.g_norm == pytest.approx(l1_norm(
        [tau ** 2, 2 * tau, 1.0, 0.0],
        np.polymul([tau ** 2, 2 * tau, 1.0, kw], [1.0, -a_m])), rel=1e-6)


def test_the_start_up_report_says_what_the_design_requires_and_which_l_the_rows_take():
    from mpd_l1_controller.design_check import startup_report
    from mpd_l1_controller.designs import DESIGNS

    def report(name, **changed):
        values = dict(DESIGNS[name].values) | {"design": name} | changed
        p = L1Params(**{k: v for k, v in values.items() if k != "design"})
        return startup_report(values, condition_9(p, (p.omega_min, p.omega_0, p.omega_max)))

    default = report("default")
    assert default.startswith("condition (9), design default: the design does not require "
                              "(9)")
    assert "envelope (L = max |theta| of the plant) does not hold for it" in default
    assert ("the rows below take L = Theta = 1, the bound of theta_hat's projection set "
            "(Theorem 3's L)") in default
    assert default.count("not met") == 3  # the rows at omega_hat's bounds and omega_0
    assert "requires (9), and mpd-l1-check's check over the plant envelope (L = max |theta| "\
        "of the plant) holds, at the well's and" in report("aggressive_9")
    assert "holds with the well's actuator, not at every" in report("search_9")
    changed = report("aggressive_9", k=-0.2)
    assert "design aggressive_9: k differs from the design's values" in changed
    assert "holds" not in changed.splitlines()[0]
