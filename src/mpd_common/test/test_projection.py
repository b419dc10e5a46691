"""Projection operator and discretisation helpers."""

import math

import numpy as np
import pytest
from mpd_common.discretize import LowPass, phi
from mpd_common.projection import proj, proj_step


def test_identity_inside_inner_boundary():
    assert proj(0.5, 3.0, 0.0, 1.0) == 3.0
    assert proj(0.5, -3.0, 0.0, 1.0) == -3.0


def test_update_fades_in_boundary_layer_and_turns_at_bound():
    lo, hi, eps = -1.0, 1.0, 0.1
    inner = 1.0 / math.sqrt(1.0 + eps)
    assert proj(inner - 1e-9, 1.0, lo, hi, eps) == pytest.approx(1.0)
    mid = 0.5 * (inner + 1.0)
    assert 0.0 < proj(mid, 1.0, lo, hi, eps) < 1.0
    assert proj(1.0, 1.0, lo, hi, eps) == pytest.approx(0.0, abs=1e-12)
    assert proj(1.05, 1.0, lo, hi, eps) < 0.0
    # moving inward is never changed
    assert proj(mid, -1.0, lo, hi, eps) == -1.0


def test_scalar_and_array_agree():
    rng = np.random.default_rng(1)
    theta = rng.uniform(-1.2, 1.2, 500)
    y = rng.normal(0.0, 5.0, 500)
    vec = proj(theta, y, -1.0, 1.0)
    scal = np.array([proj(float(a), float(b), -1.0, 1.0) for a, b in zip(theta, y, strict=True)])
    np.testing.assert_allclose(vec, scal)


def test_projected_steps_never_leave_bounds():
    rng = np.random.default_rng(2)
    theta = 0.0
    for _ in range(20000):
        theta = proj_step(theta, float(rng.normal(0.0, 100.0)), 0.05, -2.0, 3.0)
        assert -2.0 <= theta <= 3.0
    arr = np.zeros(100)
    for _ in range(2000):
        arr = proj_step(arr, rng.normal(0.0, 100.0, 100), 0.05, -2.0, 3.0)
        assert np.all((arr >= -2.0) & (arr <= 3.0))


def test_phi_matches_integral():
    assert phi(-0.15, 0.05) == pytest.approx((math.exp(-0.15 * 0.05) - 1.0) / -0.15)
    assert phi(0.0, 0.05) == 0.05


def test_lowpass_is_exact_zoh_of_first_order():
    lp = LowPass(20.0, 0.01)
    y = 0.0
    for _ in range(10):
        y = lp.step(y, 1.0)
    assert y == pytest.approx(1.0 - math.exp(-20.0 * 0.1))
    with pytest.raises(ValueError):
        LowPass(-1.0, 0.01)
    with pytest.raises(ValueError):
        LowPass(1.0, float("nan"))
