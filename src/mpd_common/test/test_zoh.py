"""zoh(A, B, T): exact ZOH discretisation of ẋ = A x + B u, against closed forms."""

import math

import numpy as np
import pytest
from mpd_common.discretize import phi, zoh


def test_integrator_gives_t():
    ad, bd = zoh([[0.0]], [[1.0]], 0.25)
    np.testing.assert_allclose(ad, [[1.0]])
    np.testing.assert_allclose(bd, [[0.25]])


def test_scalar_system_matches_exp_and_phi():
    # scalars are taken as 1x1 matrices; the result is e^{aT} and Φ(a, T) b
    ad, bd = zoh(-2.0, 3.0, 0.1)
    assert ad.shape == (1, 1) and bd.shape == (1, 1)
    assert ad[0, 0] == pytest.approx(math.exp(-0.2), rel=1e-12)
    assert bd[0, 0] == pytest.approx(3.0 * phi(-2.0, 0.1), rel=1e-12)


def test_singular_double_integrator():
    T = 0.3
    ad, bd = zoh([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], T)  # a 1-D B is one input column
    np.testing.assert_allclose(ad, [[1.0, T], [0.0, 1.0]], atol=1e-14)
    np.testing.assert_allclose(bd, [[T * T / 2.0], [T]], rtol=1e-12)


def test_diagonal_system_with_two_inputs():
    T = 0.2
    ad, bd = zoh([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 0.0], [0.0, 4.0]], T)
    np.testing.assert_allclose(ad, np.diag([math.exp(-T), math.exp(-2.0 * T)]), atol=1e-14)
    np.testing.assert_allclose(bd, np.diag([phi(-1.0, T), 4.0 * phi(-2.0, T)]), atol=1e-14)


def test_oscillator_steps_like_a_fine_simulation():
    # second-order lag (the controller's lead/lag form): one ZOH step of T equals many small
    # exact steps of T/n with the input held
    a0, a1, T = 4.0, 1.2, 0.5
    A, B = [[0.0, 1.0], [-a0, -a1]], [[0.0], [1.0]]
    ad, bd = zoh(A, B, T)
    ad_n, bd_n = zoh(A, B, T / 50)
    x, x_fine, u = np.array([[1.0], [-0.5]]), np.array([[1.0], [-0.5]]), 2.0
    x = ad @ x + bd * u
    for _ in range(50):
        x_fine = ad_n @ x_fine + bd_n * u
    np.testing.assert_allclose(x, x_fine, rtol=1e-10, atol=1e-12)
    # and the steady state of the held input: x = -A^{-1} B u, reached by many steps
    xs = np.zeros((2, 1))
    for _ in range(400):
        xs = ad @ xs + bd * u
    np.testing.assert_allclose(xs, [[u / a0], [0.0]], atol=1e-9)


@pytest.mark.parametrize("T", [0.0, -0.1, math.inf, math.nan])
def test_rejects_a_sample_time_that_is_not_positive_and_finite(T):
    with pytest.raises(ValueError, match=r"^sample time T must be positive and finite, got \S+$"):
        zoh([[0.0]], [[1.0]], T)


def test_accepts_a_short_sample_time():
    ad, bd = zoh([[-1.0]], [[1.0]], 0.5)
    assert bd[0, 0] == pytest.approx(phi(-1.0, 0.5))
