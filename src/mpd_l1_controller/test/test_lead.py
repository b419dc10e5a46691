"""The lead L(s) = (s² + 2ζωs + ω²) / (ω² (τs + 1)²) of D(s) = L(s)/s, stepped exactly (ZOH)."""

import math

import numpy as np
import pytest
from mpd_l1_controller.lead import Lead
from scipy import signal

T = 0.05


def _zoh_reference(tau, wn, zeta, u):
    """The ZOH discretisation of L(s) by scipy, simulated on the input sequence u."""
    num = [1.0, 2.0 * zeta * wn, wn ** 2]
    den = np.polymul([tau, 1.0], [tau, 1.0]) * wn ** 2
    sys_d = signal.cont2discrete((num, den), T, method="zoh")
    _, y = signal.dlsim((sys_d[0], sys_d[1], sys_d[2]), u)
    return y[:, 0]


@pytest.mark.parametrize("tau, wn, zeta", [(0.4, 1.7, 0.55), (1.3, 0.6, 1.4)])
def test_lead_is_the_zoh_discretisation_of_its_transfer_function(tau, wn, zeta):
    k = np.arange(120)
    u = np.sin(0.13 * k) + 0.4 * np.cos(0.71 * k) + (k > 30)
    lead = Lead(tau, wn, zeta, T)  # a fresh lead starts at rest, as after reset()
    y = [lead.step(float(e)) for e in u]
    np.testing.assert_allclose(y, _zoh_reference(tau, wn, zeta, u), rtol=1e-9, atol=1e-12)


def test_lead_has_unit_dc_gain_and_its_high_frequency_gain_is_one_over_wn2_tau2():
    tau, wn, zeta = 0.4, 1.7, 0.55
    lead = Lead(tau, wn, zeta, T)
    assert lead.d == pytest.approx(1.0 / (wn ** 2 * tau ** 2), rel=1e-15)
    first = lead.step(2.0)  # the biproper part answers at once
    assert first == pytest.approx(2.0 / (wn ** 2 * tau ** 2), rel=1e-12)
    for _ in range(2000):  # 100 s = 250 τ: settled
        last = lead.step(2.0)
    assert last == pytest.approx(2.0, rel=1e-12)  # L(0) = 1


def test_reset_returns_the_lead_to_rest_for_one_run_or_a_batch():
    tau, wn, zeta = 0.4, 1.7, 0.55
    fresh = Lead(tau, wn, zeta, T)
    expected = [fresh.step(e) for e in (1.0, -0.5, 0.25)]
    lead = Lead(tau, wn, zeta, T)
    for e in (3.0, 1.0, -2.0):
        lead.step(e)
    lead.reset()
    assert (lead.x0, lead.x1) == (0.0, 0.0)
    assert [lead.step(e) for e in (1.0, -0.5, 0.25)] == expected
    lead.reset((3,))
    assert lead.x0.shape == lead.x1.shape == (3,)
    assert not lead.x0.any() and not lead.x1.any()
    batch = [lead.step(np.array([e, 2.0 * e, 0.0])) for e in (1.0, -0.5, 0.25)]
    for y, one in zip(batch, expected, strict=True):
        assert y[0] == one and y[1] == pytest.approx(2.0 * one, rel=1e-15) and y[2] == 0.0


@pytest.mark.parametrize("tau, wn, zeta", [
    (0.0, 1.0, 0.7), (-0.4, 1.0, 0.7), (0.4, 0.0, 0.7), (0.4, -1.0, 0.7), (0.4, 1.0, 0.0),
    (0.4, 1.0, -0.7), (math.inf, 1.0, 0.7), (0.4, math.inf, 0.7), (0.4, 1.0, math.inf),
    (math.nan, 1.0, 0.7)])
def test_a_lead_without_positive_finite_tau_wn_zeta_is_refused(tau, wn, zeta):
    with pytest.raises(ValueError) as info:
        Lead(tau, wn, zeta, T)
    assert str(info.value) == f"lead needs tau, wn, zeta > 0, got {tau}, {wn}, {zeta}"
