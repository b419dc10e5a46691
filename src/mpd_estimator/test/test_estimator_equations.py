"""The sampled estimator against its equations written out (module docstring of estimator.py),
its initialisation and parameter changes, the error-loop poles, and a batch of runs."""

import math

import numpy as np
import pytest
from mpd_common.projection import proj_step
from mpd_estimator.estimator import BottomholeEstimator, check_stable, error_poles
from mpd_estimator.params import EstimatorParams

# every value distinct from the defaults and from each other
ODD = EstimatorParams(beta_d=13000.0, V_d=27.0, M_d=5600.0, F_d=160000.0, rho_d=1300e-5,
                      h_bit=1900.0, g=9.81, k1=0.05, gamma_1=0.7, k2=70000.0, gamma_2=500000.0,
                      c1=15.0, c2=25.0, q_bit_min=-0.02, q_bit_max=0.05, zeta_min=50.0,
                      zeta_max=900.0, proj_eps=0.2)
T = 0.01


class _Reference:
    """Eqs. (2)-(5) as sampled in estimator.py's docstring, with plain floats."""

    def __init__(self, p, xi_1, xi_2, q_hat, zeta_hat, q_bar, zeta_bar):
        self.p = p
        self.xi_1, self.xi_2, self.q_hat, self.zeta_hat = xi_1, xi_2, q_hat, zeta_hat
        self.q_bar, self.zeta_bar = q_bar, zeta_bar

    def step(self, p_pump, q_pump):
        p = self.p
        b1, b2 = p.beta_d / p.V_d, 1.0 / p.M_d
        e1 = self.xi_1 - p_pump
        q_hat = proj_step(self.q_hat, e1, p.gamma_1 * T, p.q_bit_min, p.q_bit_max, p.proj_eps)
        self.xi_1 = p_pump + e1 * math.exp(-p.k1 * b1 * T) + T * b1 * (q_pump - q_hat)
        e2 = self.xi_2 - q_hat
        zeta_hat = proj_step(self.zeta_hat, e2, p.gamma_2 * T, p.zeta_min, p.zeta_max,
                             p.proj_eps)
        self.xi_2 = (q_hat + e2 * math.exp(-p.k2 * b2 * T)
                     + T * b2 * (p_pump + p.rho_d * p.g * p.h_bit - zeta_hat))
        self.q_hat, self.zeta_hat = q_hat, zeta_hat
        a1, a2 = math.exp(-p.c1 * T), math.exp(-p.c2 * T)
        self.q_bar = a1 * self.q_bar + (1.0 - a1) * q_hat
        self.zeta_bar = a2 * self.zeta_bar + (1.0 - a2) * zeta_hat
        p_bar = self.zeta_bar - p.F_d * self.q_bar * abs(self.q_bar)
        return (p_bar, self.q_bar, self.zeta_bar, q_hat, zeta_hat, e1, e2)


def _set(est, ref):
    est.xi_1, est.xi_2, est.q_bit_hat, est.zeta_hat = ref.xi_1, ref.xi_2, ref.q_hat, ref.zeta_hat
    est.q_bit_bar, est.zeta_bar = ref.q_bar, ref.zeta_bar


@pytest.mark.parametrize("state", [
    (92.0, 0.0108, 0.0095, 330.0, 0.0099, 335.0),  # off equilibrium, inside the bounds
    (60.0, -0.003, -0.004, 200.0, -0.006, 210.0),  # reversed flow: q̄|q̄| keeps the sign
    (95.0, 0.049, 0.0495, 890.0, 0.048, 880.0),  # in the projection's boundary layer
])
def test_steps_follow_the_sampled_equations(state):
    xi_1, xi_2, q_hat, zeta_hat, q_bar, zeta_bar = state
    ref = _Reference(ODD, xi_1, xi_2, q_hat, zeta_hat, q_bar, zeta_bar)
    est = BottomholeEstimator(ODD, T)
    est.reset(90.0, 0.01)
    _set(est, ref)
    rng = np.random.default_rng(4)
    for _ in range(40):
        p_pump, q_pump = float(rng.uniform(80.0, 100.0)), float(rng.uniform(0.005, 0.015))
        got = est.step(p_pump, q_pump)
        want = ref.step(p_pump, q_pump)
        np.testing.assert_allclose(tuple(got), want, rtol=1e-11, atol=1e-13)
        assert (got.p_bit, got.q_bit, got.zeta) == tuple(got[:3])
        assert got.q_bit_hat == est.q_bit_hat and got.zeta_hat == est.zeta_hat


def test_reset_starts_at_the_implied_equilibrium():
    est = BottomholeEstimator(ODD, T)
    assert est.initialised is False
    # before the first measurement every state reads 0.0 (a float, e.g. for diagnostics)
    states = (est.xi_1, est.xi_2, est.q_bit_hat, est.zeta_hat, est.q_bit_bar, est.zeta_bar)
    assert all(type(v) is float and v == 0.0 for v in states)
    est.reset(90.0, 0.012)
    rho_gh = ODD.rho_d * ODD.g * ODD.h_bit
    assert est.initialised
    assert (est.xi_1, est.xi_2, est.q_bit_hat, est.q_bit_bar) == (90.0, 0.012, 0.012, 0.012)
    assert est.zeta_hat == est.zeta_bar == pytest.approx(90.0 + rho_gh)
    # a measurement outside the bounds starts at the bound
    est.reset(2000.0, 0.5)
    assert est.q_bit_hat == est.xi_2 == est.q_bit_bar == ODD.q_bit_max
    assert est.zeta_hat == est.zeta_bar == ODD.zeta_max
    est.reset(-500.0, -0.5)
    assert est.q_bit_hat == ODD.q_bit_min and est.zeta_hat == ODD.zeta_min


def test_first_step_initialises_from_its_own_measurement():
    a, b = BottomholeEstimator(ODD, T), BottomholeEstimator(ODD, T)
    b.reset(90.0, 0.012)
    assert tuple(a.step(90.0, 0.012)) == tuple(b.step(90.0, 0.012))
    assert a.initialised


def test_parameter_change_keeps_the_state_clipped_into_the_new_bounds():
    est = BottomholeEstimator(ODD, T)
    est.reset(90.0, 0.04)
    zeta = est.zeta_hat
    narrow = ODD.replace(q_bit_max=0.03, zeta_min=zeta + 10.0, zeta_max=zeta + 100.0)
    est.set_params(narrow)
    assert est.params is narrow
    assert est.q_bit_hat == 0.03 and est.zeta_hat == zeta + 10.0
    assert est.xi_1 == 90.0  # the predictor states are kept
    wide = ODD.replace(c1=5.0)
    est.set_params(wide)
    assert est.q_bit_hat == 0.03  # inside the bounds: unchanged
    # the new filter applies: one step from a filter state off the estimate
    est.q_bit_bar = 0.0
    e = est.step(90.0, 0.03)
    assert e.q_bit == pytest.approx((1.0 - math.exp(-5.0 * T)) * e.q_bit_hat)
    with pytest.raises(ValueError, match="unstable"):
        est.set_params(EstimatorParams.from_bandwidth(400.0, 10.0))
    assert est.params is wide


def test_error_poles_have_the_sampled_loops_trace_and_determinant():
    # loop state (q̃, e): det = α = e^{−kbT}, trace = 1 + α − T² b Γ
    for p, dt in ((EstimatorParams(), 0.01), (ODD, 0.02)):
        for poles, (k, gamma, b) in zip(error_poles(p, dt),
                                        ((p.k1, p.gamma_1, p.beta_d / p.V_d),
                                         (p.k2, p.gamma_2, 1.0 / p.M_d)), strict=True):
            alpha = math.exp(-k * b * dt)
            assert np.prod(poles).real == pytest.approx(alpha, rel=1e-9)
            assert np.sum(poles).real == pytest.approx(1.0 + alpha - dt * dt * b * gamma,
                                                       rel=1e-9)


def test_stability_check_names_the_loop_and_the_sample_time():
    check_stable(EstimatorParams(), 0.01)
    for T_bad in (0.0, -0.01, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^estimator sample time must be positive, got "):
            check_stable(EstimatorParams(), T_bad)
    with pytest.raises(ValueError, match=r"^estimator loop 1 \(k1, gamma_1\) is unstable at "
                                         r"T = 0.01 s: discrete pole radius \S+ >= 1; lower the "
                                         r"gains or the sample time$"):
        check_stable(EstimatorParams.from_bandwidth(400.0, 10.0), 0.01)
    with pytest.raises(ValueError, match=r"^estimator loop 2 \(k2, gamma_2\) is unstable at "
                                         r"T = 0.01 s"):
        check_stable(EstimatorParams.from_bandwidth(20.0, 400.0), 0.01)
    with pytest.raises(ValueError, match="unstable"):
        BottomholeEstimator(EstimatorParams.from_bandwidth(20.0, 400.0), 0.01)


def test_gains_just_past_the_stability_boundary_are_refused():
    # loop 1 gets a real pole at -1 when T² b Γ₁ = 2 (1 + e^{−k1 b T}): 5 % inside and outside
    p, dt = EstimatorParams(), 0.01
    b = p.beta_d / p.V_d
    boundary = 2.0 * (1.0 + math.exp(-p.k1 * b * dt)) / (dt * dt * b)
    check_stable(p.replace(gamma_1=0.95 * boundary), dt)
    outside = p.replace(gamma_1=1.05 * boundary)
    assert 1.0 < np.max(np.abs(error_poles(outside, dt)[0])) < 2.0
    with pytest.raises(ValueError, match="loop 1 .* unstable"):
        check_stable(outside, dt)


def test_batch_of_runs_equals_single_runs():
    # N runs through one estimator with arrays: steady, transient, and runs driven into the
    # projection bounds by garbage inputs (the batch branches of proj and clip)
    n = 5
    est = BottomholeEstimator(ODD, T)
    singles = [BottomholeEstimator(ODD, T) for _ in range(n)]
    rng = np.random.default_rng(5)
    for k in range(400):
        p_pump = np.array([90.0, 90.0 + 5.0 * math.sin(0.01 * k), 90.0 + 0.02 * k,
                           float(rng.uniform(-500.0, 1500.0)), 60.0])
        q_pump = np.array([0.01, 0.01, 0.012, float(rng.uniform(0.0, 0.1)), -0.003])
        got = est.step(p_pump, q_pump)
        for i, s in enumerate(singles):
            want = s.step(float(p_pump[i]), float(q_pump[i]))
            np.testing.assert_allclose([v[i] for v in got], tuple(want), rtol=1e-12,
                                       atol=1e-15)
    assert np.all(est.q_bit_hat <= ODD.q_bit_max) and np.all(est.zeta_hat >= ODD.zeta_min)
