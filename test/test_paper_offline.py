"""The paper's Section 5 claims on the offline simulation, choke opening saturated to [0, 1]."""

import functools

import numpy as np
import pytest
from mpd_common.units import m3s_to_lpm
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import simulate

PAPER = ("paper_decoupled", "paper_integrated", "paper_delay_unmodified",
         "paper_delay_compensated", "paper_steps", "paper_pump_drop")


@functools.cache
def run(name, **plant):
    return simulate(get_scenario(name), {"plant": dict(plant)} if plant else None)


def settle_time(t, p, r, band):
    """First time after which |p - r| stays within band."""
    outside = np.abs(p - r) > band
    return float(t[np.nonzero(outside)[0][-1] + 1]) if outside.any() else float(t[0])


@pytest.mark.parametrize("name", ["paper_integrated", "paper_decoupled"])
def test_set_point_340_reached_without_overshoot(name):
    res = run(name)
    t, p = res["t"], res["p_bit"]
    assert np.all(np.abs(p[t >= 25.0] - 340.0) <= 1.0)
    assert np.all(np.abs(p[t >= 60.0] - 340.0) <= 0.1)
    assert p.max() - 340.0 <= 1.0
    assert np.all((res["u_c"] >= 0.0) & (res["u_c"] <= 1.0))
    assert res["u_c"].min() == 0.0  # the choke really saturates closed on the way up
    # report: settling to ±1 bar in about 17-18 s (physical limit about 13 s)
    assert settle_time(t, p, 340.0, 1.0) < 20.0


@pytest.mark.parametrize("name", PAPER)
def test_estimation_error_after_five_seconds(name):
    res = run(name)
    late = res["t"] >= 5.0
    assert np.max(np.abs(res["p_bit_est"] - res["p_bit"])[late]) < 1.0
    assert np.max(m3s_to_lpm(np.abs(res["q_bit_est"] - res["q_bit"]))[late]) < 15.0


def test_delay_destabilises_unmodified_and_tau0_restores():
    bad = run("paper_delay_unmodified")
    last = bad["t"] >= bad["t"][-1] - 20.0
    assert np.ptp(bad["p_bit"][last]) > 1.0
    good = run("paper_delay_compensated")
    assert np.all(np.abs(good["p_bit"][good["t"] >= 40.0] - 340.0) <= 1.0)


def test_scaled_step_responses_coincide():
    res = run("paper_steps")
    t, p = res["t"], res["p_bit"]
    segments = []
    for start, before in ((0.0, 320.0), (50.0, 340.0), (100.0, 360.0)):
        window = (t >= start) & (t < start + 50.0)
        segments.append((p[window] - before) / 20.0)
    n = min(len(s) for s in segments)
    for a in segments:
        for b in segments:
            assert np.max(np.abs(a[:n] - b[:n])) < 0.05


def test_pump_drop_is_held():
    res = run("paper_pump_drop")
    t, p = res["t"], res["p_bit"]
    after = t >= 40.0
    assert np.max(np.abs(p[after] - 340.0)) <= 5.0
    assert np.all(np.abs(p[t >= 65.0] - 340.0) <= 1.0)
    assert res["q_pump"][0] == pytest.approx(1000 / 60000)
    assert res["q_pump"][-1] == pytest.approx(250 / 60000)


def test_robust_to_annulus_uncertainty():
    res = run("paper_integrated", F_a=20800 * 1.3, rho_a=1250e-5 * 1.05, beta_a=14000 * 0.7)
    t, p = res["t"], res["p_bit"]
    assert np.all(np.abs(p[t >= 35.0] - 340.0) <= 1.0)
    assert p.max() - 340.0 <= 3.0


def test_all_scenarios_start_at_320_steady_state():
    for name in PAPER:
        res = run(name)
        assert res["p_bit"][0] == pytest.approx(320.0, abs=1e-9)
