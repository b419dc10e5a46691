"""Properties of the projection operator, the ZOH helpers and the scalar-or-batch helpers that
the basic tests (test_projection.py) leave open: boxes other than [-1, 1], the default boundary
layer, the direction of a projected step, the long-sample limit of Φ, argument checks, and the
batch (ndarray) branches run against the scalar ones."""

import math

import numpy as np
import pytest
from mpd_common.batch import clip, is_batch, sqrt
from mpd_common.discretize import LowPass, phi
from mpd_common.projection import proj, proj_step

# boxes of other widths than 2 and off-centre: a half width h != 1 tells h² from h/h
BOXES = [(0.0, 4.0), (2.0, 2.5), (-300.0, -100.0), (1e-3, 0.02)]


def _f(theta, lo, hi, eps):
    """The boundary function f(θ) of the module docstring, written out independently."""
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return ((1.0 + eps) * (theta - c) ** 2 - h ** 2) / (eps * h ** 2)


@pytest.mark.parametrize("lo, hi", BOXES)
def test_update_vanishes_on_either_bound_of_any_box(lo, hi):
    assert proj(hi, 1.0, lo, hi) == pytest.approx(0.0, abs=1e-9)
    assert proj(lo, -1.0, lo, hi) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(proj(np.array([lo, hi]), np.array([-1.0, 1.0]), lo, hi),
                               [0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("lo, hi", BOXES)
@pytest.mark.parametrize("eps", [0.1, 0.3])
def test_outward_update_is_scaled_by_one_minus_f_in_the_layer_of_any_box(lo, hi, eps):
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    inner = h / math.sqrt(1.0 + eps)
    for frac in (0.2, 0.5, 0.9):  # positions across the boundary layer
        d = inner + frac * (h - inner)
        for theta, y in ((c + d, 2.5), (c - d, -2.5)):
            expected = y * (1.0 - _f(theta, lo, hi, eps))
            assert 0.0 < expected / y < 1.0
            assert proj(theta, y, lo, hi, eps) == pytest.approx(expected, rel=1e-9)
            assert proj(np.array([theta]), np.array([y]), lo, hi, eps)[0] == pytest.approx(
                expected, rel=1e-9)
            # inward updates pass unchanged
            assert proj(theta, -y, lo, hi, eps) == -y


def test_default_boundary_layer_is_ten_percent():
    lo, hi, theta, y = -1.0, 1.0, 0.96, 1.0
    expected = y * (1.0 - _f(theta, lo, hi, 0.1))
    assert expected == pytest.approx(0.8624)
    assert proj(theta, y, lo, hi) == pytest.approx(expected)
    assert proj_step(theta, y, 0.01, lo, hi) == pytest.approx(theta + 0.01 * expected)


def test_projected_step_moves_along_the_update():
    assert proj_step(0.0, 2.0, 0.1, -1.0, 1.0) == pytest.approx(0.2)
    assert proj_step(0.0, -2.0, 0.1, -1.0, 1.0) == pytest.approx(-0.2)
    assert proj_step(3.0, 1.0, 0.5, 0.0, 10.0) == pytest.approx(3.5)
    out = proj_step(np.array([0.0, 0.0, 3.0]), np.array([2.0, -2.0, 1.0]), 0.1, -1.0, 10.0)
    np.testing.assert_allclose(out, [0.2, -0.2, 3.1])


def test_batch_with_runs_at_the_centre_raises_no_floating_point_error():
    # a batch whose estimates start at the centre of the box (θ − c = 0) next to runs in the
    # layer: the batch branch must not divide by θ − c or otherwise trip a numpy FP error
    theta = np.array([0.5, 0.99, 0.01, 0.5])
    y = np.array([1.0, 1.0, -1.0, 0.0])
    with np.errstate(all="raise"):
        out = proj(theta, y, 0.0, 1.0)
        stepped = proj_step(theta, y, 0.01, 0.0, 1.0)
    expected = [proj(float(t), float(v), 0.0, 1.0) for t, v in zip(theta, y, strict=True)]
    np.testing.assert_array_equal(out, expected)
    assert stepped[0] == pytest.approx(0.51) and stepped[3] == 0.5


def test_one_estimate_against_a_batch_of_errors():
    # a scalar estimate with an array of updates (what differs between runs is the error only)
    y = np.array([1.0, -1.0, 3.0])
    out = proj(0.98, y, -1.0, 1.0)
    assert isinstance(out, np.ndarray)
    np.testing.assert_allclose(out, [proj(0.98, float(v), -1.0, 1.0) for v in y])
    assert proj_step(0.0, y, 0.1, -1.0, 1.0) == pytest.approx([0.1, -0.1, 0.3])


def test_is_batch_when_either_argument_is_an_array():
    a = np.zeros(3)
    assert is_batch(a) and is_batch(a, 1.0) and is_batch(1.0, a) and is_batch(a, a)
    assert not is_batch(1.0) and not is_batch(1.0, 2.0)


def test_sqrt_scalar_and_batch_agree():
    x = np.array([0.0, 2.0, 91.483, 1e-300])
    roots = sqrt(x)
    assert isinstance(roots, np.ndarray) and isinstance(sqrt(2.0), float)
    assert [sqrt(float(v)) for v in x] == list(roots)  # a batch equals the single runs
    assert sqrt(4.0) == 2.0


def test_clip_scalar_and_batch():
    assert clip(-2.0, -1.0, 1.0) == -1.0 and clip(2.0, -1.0, 1.0) == 1.0
    assert clip(0.25, -1.0, 1.0) == 0.25
    np.testing.assert_array_equal(clip(np.array([-2.0, 0.25, 2.0]), -1.0, 1.0), [-1.0, 0.25, 1.0])
    # array bounds with a scalar value: one bound per run
    np.testing.assert_array_equal(clip(0.5, np.array([0.0, 0.6]), np.array([0.4, 1.0])),
                                  [0.4, 0.6])


def test_phi_tends_to_minus_one_over_a_for_a_long_stable_sample():
    # Φ(a, T) = (e^{aT} − 1)/a → −1/a as T → ∞ for a < 0 (the shortcut Φ = T is for aT → 0)
    assert phi(-2.0, 1e10) == pytest.approx(0.5)
    assert phi(-1e-3, 1e7) == pytest.approx(1000.0)


@pytest.mark.parametrize("a_t", [1e-9, 1.5e-9, 3e-9, -1e-9, -1.5e-9])
def test_phi_is_exact_from_where_its_small_argument_shortcut_ends(a_t):
    # below |aT| = 1e-9 Φ = T (relative error aT/2 < 5e-10); from there on the exact formula
    T = 0.5
    a = a_t / T
    series = T * (1.0 + a_t / 2.0 + a_t * a_t / 6.0)
    assert phi(a, T) == pytest.approx(series, rel=1e-15)


def test_lowpass_keeps_its_settings_and_scales_the_input():
    lp = LowPass(20.0, 0.01)
    assert (lp.c, lp.T) == (20.0, 0.01)
    alpha = math.exp(-0.2)
    assert lp.alpha == pytest.approx(alpha)
    assert lp.step(1.0, 4.0) == pytest.approx(alpha + (1.0 - alpha) * 4.0)
    np.testing.assert_allclose(lp.step(np.array([0.0, 1.0]), np.array([2.0, -3.0])),
                               [(1.0 - alpha) * 2.0, alpha - (1.0 - alpha) * 3.0])
    assert LowPass(0.5, 0.01).alpha == pytest.approx(math.exp(-0.005))  # c < 1 rad/s is valid


@pytest.mark.parametrize("c", [0.0, -1.0, math.inf, math.nan])
def test_lowpass_rejects_a_bandwidth_that_is_not_positive_and_finite(c):
    with pytest.raises(ValueError, match=r"^low-pass bandwidth c must be positive and finite, "
                                         r"got \S+$"):
        LowPass(c, 0.01)


@pytest.mark.parametrize("T", [0.0, -0.01, math.inf, math.nan])
def test_lowpass_rejects_a_sample_time_that_is_not_positive_and_finite(T):
    with pytest.raises(ValueError, match=r"^sample time T must be positive and finite, got \S+$"):
        LowPass(1.0, T)
