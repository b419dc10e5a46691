"""The paper's Section 5 claims on the offline simulation, choke opening saturated to [0, 1]."""

import dataclasses
import functools

import numpy as np
import pytest
from mpd_rig.analysis.paper_claims import CHECKS, check, settle_time
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario


@functools.cache
def run(name, **plant):
    """The scenario's run on a changed plant (the shipped plant's: the ``offline`` fixture)."""
    return simulate(get_scenario(name), {"plant": dict(plant)})


@functools.cache
def long_run(name):
    """The scenario run for four times its duration."""
    scenario = get_scenario(name)
    return simulate(dataclasses.replace(scenario, duration=4.0 * scenario.duration))


#: the claims whose runs take the longest (the 1 s input delay): in the full suite only
SLOW_CLAIMS = ("paper_delay_compensated", "paper_delay_unmodified")


def run_data(name, offline) -> dict:
    """The columns of the scenario's run (``offline``: the session's shared runs); of a slow
    claim, the first samples of its long run, which are that run (a sample does not depend on
    the run's duration, see test_a_longer_run_starts_with_the_shorter_one)."""
    if name not in SLOW_CLAIMS:
        return offline.run(name)
    data = long_run(name).data
    samples = int(np.searchsorted(data["t"], get_scenario(name).duration + 1e-9))
    return {k: v[:samples] for k, v in data.items()}


def test_a_longer_run_starts_with_the_shorter_one():
    # the 1 s input delay, the compensating predictor and an event (paper_delay_compensated
    # with paper_pump_drop's pump drop at 5 s): every column, sample for sample
    scenario = get_scenario("paper_delay_compensated")
    drop = get_scenario("paper_pump_drop").events
    short, longer = (simulate(dataclasses.replace(scenario, duration=d, events=tuple(
        dataclasses.replace(e, t=5.0) for e in drop))).data for d in (8.0, 16.0))
    assert len(longer["t"]) == 2 * len(short["t"]) - 1
    for k, v in short.items():
        np.testing.assert_array_equal(longer[k][:len(v)], v, err_msg=k)


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_CLAIMS
                                  else n for n in sorted(CHECKS)])
def test_paper_claims_hold_offline(name, offline):
    claims = check(name, run_data(name, offline))
    assert claims and all(c.holds for c in claims), "\n".join(map(str, claims))


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CHECKS))
def test_paper_claims_hold_at_four_times_the_duration(name):
    # a claim about stability, not about a window: it must not depend on when the run stops
    claims = check(name, long_run(name).data)
    assert claims and all(c.holds for c in claims), "\n".join(map(str, claims))


def test_unmodified_delay_check_fails_on_a_decaying_oscillation():
    # the instability check must refuse a loop that rings down, whatever the run length
    t = np.arange(0.0, 800.0, 0.01)
    for tau in (200.0, 2000.0):
        p = 340.0 + 4.0 * np.exp(-t / tau) * np.sin(0.5 * t)
        claims = CHECKS["paper_delay_unmodified"][0]({"t": t, "p_bit": p})
        assert not all(c.holds for c in claims)
    steady = 340.0 + 4.0 * np.sin(0.5 * t)  # a limit cycle passes
    assert all(c.holds for c in CHECKS["paper_delay_unmodified"][0]({"t": t, "p_bit": steady}))
    short = t < 440.0  # too short a run to tell: refused (the first 400 s fail the ratio)
    with pytest.raises(ValueError, match="at least 450 s"):
        CHECKS["paper_delay_unmodified"][0]({"t": t[short], "p_bit": steady[short]})


def test_unmodified_delay_check_takes_a_limit_cycle_at_the_opening_limits():
    # the opening bangs between 0 and 1 in both windows: the amplitude drifts by 0.1 % with
    # the sampling of the peaks, and the saturation, not a decay, sets it
    t = np.arange(0.0, 800.0, 0.01)
    p = 340.0 + 4.0 * (1.0 - 5e-6 * t) * np.sin(0.5 * t)
    u = np.clip(0.5 + 2.0 * np.sin(0.5 * t - 1.0), 0.0, 1.0)
    check_ = CHECKS["paper_delay_unmodified"][0]
    assert not all(c.holds for c in check_({"t": t, "p_bit": p}))  # ratio 0.9977 alone
    assert all(c.holds for c in check_({"t": t, "p_bit": p, "u_c": u}))
    # an oscillation that leaves the limits late in the run is not a limit cycle
    u_late = np.where(t > 600.0, np.clip(u, 0.1, 0.9), u)
    assert not all(c.holds for c in check_({"t": t, "p_bit": p, "u_c": u_late}))


@pytest.mark.parametrize("name", ["paper_integrated", "paper_decoupled"])
def test_a_fast_design_saturates_the_choke_and_settles_near_the_physical_limit(name, offline):
    # aggressive_9, whose reference model is faster than the closed choke allows
    res = offline.run(name, design="aggressive_9")
    assert np.all((res["u_c"] >= 0.0) & (res["u_c"] <= 1.0))
    assert res["u_c"].min() == 0.0  # the choke really closes fully on the way up
    # the physics allow about 13 s for +20 bar at 600 l/min; the paper shows about 15 s
    # measured 14.84 s (integrated), 14.83 s (decoupled) (PI: 14.5 s)
    assert 13.0 < settle_time(res["t"], res["p_bit"], 340.0, 1.0) <= 15.0
    assert res["p_bit"].max() - 340.0 <= 0.5


def test_pump_drop_starts_at_1000_and_drops_to_250_lpm(offline):
    res = offline.run("paper_pump_drop")
    assert res["q_pump"][0] == pytest.approx(1000 / 60000)
    assert res["q_pump"][-1] == pytest.approx(250 / 60000)
    i = np.searchsorted(res["t"], 40.0)
    assert res["q_pump"][i - 1] == pytest.approx(1000 / 60000)
    assert res["q_pump"][i] == pytest.approx(250 / 60000)


def test_robust_to_annulus_uncertainty():
    res = run("paper_integrated", F_a=20800 * 1.3, rho_a=1250e-5 * 1.05, beta_a=14000 * 0.7)
    t, p = res["t"], res["p_bit"]
    assert np.all(np.abs(p[t >= 35.0] - 340.0) <= 1.0)
    assert p.max() - 340.0 <= 3.0


@pytest.mark.slow
def test_all_scenarios_start_at_320_steady_state(offline):
    for name in CHECKS:
        assert run_data(name, offline)["p_bit"][0] == pytest.approx(320.0, abs=1e-9)


@pytest.mark.slow
def test_telemetry_correction_removes_drill_string_bias_offline(offline):
    corrected = offline.run("telemetry_bias")
    raw = offline.run("telemetry_bias_uncorrected")
    last = corrected["t"] >= 180.0
    assert np.mean(raw["p_bit"][last] - 340.0) > 1.0  # the uncorrected loop is biased
    assert np.max(np.abs(corrected["p_bit"][last] - 340.0)) < 0.3
