"""The input delay (single and per-run delays) and the mud-pulse telemetry: edge cases of their
timing (the 1 ns tolerance for sample times on a grid), changes at run time, and checks."""

import math

import numpy as np
import pytest
from mpd_plant_sim.delay import InputDelay
from mpd_plant_sim.telemetry import MudPulseTelemetry

# ---- input delay ------------------------------------------------------------------------


def test_value_becomes_due_exactly_tau_after_its_push_within_1_ns():
    d = InputDelay(1.0, 0.3)
    d.push(0.0, 0.5)
    assert d.value(1.0 - 1.5e-9) == 0.3  # 1.5 ns early: not yet
    assert d.value(1.0 - 0.5e-9) == 0.5  # within the rounding tolerance
    z = InputDelay(0.0, 0.3)
    z.push(1e-9, 0.5)  # due at t − τ + 1 ns = 1e-9 exactly: the tolerance is inclusive
    assert z.value(0.0) == 0.5


def test_two_pushes_at_the_same_time_keep_the_last():
    d = InputDelay(0.5, 0.0)
    d.push(1.0, 0.2)
    d.push(1.0, 0.4)
    assert d.value(1.49) == 0.0 and d.value(1.5) == 0.4


def test_changing_tau_at_run_time():
    d = InputDelay(1.0, 0.0)
    d.push(0.0, 0.2)
    d.push(0.4, 0.6)
    assert d.value(0.5) == 0.0
    d.tau = 0.1  # shorter: everything pushed up to t − 0.1 is released at once
    assert d.tau == 0.1 and d.value(0.5) == 0.6
    d.tau = 2.0  # longer: the released value holds
    assert d.value(0.6) == 0.6
    with pytest.raises(ValueError, match=r"^input delay tau must be finite and >= 0, got -0.1$"):
        d.tau = -0.1
    with pytest.raises(ValueError, match="finite"):
        d.tau = math.inf
    assert d.tau == 2.0
    assert InputDelay(0.0, 1.0).value(0.0) == 1.0  # zero delay is valid


def test_pushes_must_not_go_back_in_time():
    d = InputDelay(0.0, 0.0)
    d.push(-5.0, 0.1)  # any first time is fine
    with pytest.raises(ValueError, match=r"^delay line input at t = -6.0 s is older than the "
                                         r"last one$"):
        d.push(-6.0, 0.2)


def test_batch_delays_equal_single_runs():
    taus = np.array([0.0, 0.25, 0.5, 1.0, 1e-9])
    batch = InputDelay(taus, 0.1)
    singles = [InputDelay(float(tau), 0.1) for tau in taus]
    pushes = {0.0: 0.2, 0.3: 0.4, 0.6: 0.6, 0.61: 0.7}
    for k in range(150):
        t = k * 0.01
        if round(t, 2) in pushes:
            for d in [batch, *singles]:
                d.push(t, pushes[round(t, 2)])
        out = batch.value(t)
        assert isinstance(out, np.ndarray) and out.shape == taus.shape
        np.testing.assert_array_equal(out, [d.value(t) for d in singles])


def test_batch_value_due_exactly_at_the_tolerance_and_held_when_tau_grows():
    d = InputDelay(np.array([0.0, 1.0]), 0.3)
    d.push(1e-9, 0.5)
    np.testing.assert_array_equal(d.value(0.0), [0.5, 0.3])
    both = InputDelay(np.array([0.0, 0.0]), 0.3)
    both.push(1e-9, 0.5)
    np.testing.assert_array_equal(both.value(0.0), [0.5, 0.5])
    both.tau = np.array([1.0, 1.0])  # longer delays: what was released holds
    np.testing.assert_array_equal(both.value(0.5), [0.5, 0.5])
    with pytest.raises(ValueError, match="tau"):
        both.tau = np.array([0.5, -0.5])



def test_batch_value_released_for_some_runs_holds_when_tau_grows_as_in_single_runs():
    taus = np.array([0.1, 0.9])
    batch, singles = InputDelay(taus, 0.0), [InputDelay(float(tau), 0.0) for tau in taus]
    for d in [batch, *singles]:
        d.push(0.0, 1.0)
        d.push(0.3, 2.0)
    np.testing.assert_array_equal(batch.value(0.5), [2.0, 0.0])  # released for run 0 only
    assert [d.value(0.5) for d in singles] == [2.0, 0.0]
    for d in [batch, *singles]:
        d.tau = 2.0 if d is not batch else np.array([2.0, 2.0])
    for t in (0.6, 1.0, 2.0, 2.4):
        np.testing.assert_array_equal(batch.value(t), [d.value(t) for d in singles])
    np.testing.assert_array_equal(batch.value(2.4), [2.0, 2.0])

def test_batch_later_pushes_overtake_earlier_ones_per_run():
    d = InputDelay(np.array([0.1, 0.9]), 0.0)
    d.push(0.0, 1.0)
    d.push(0.5, 2.0)
    d.push(0.7, 3.0)
    np.testing.assert_array_equal(d.value(0.85), [3.0, 0.0])
    np.testing.assert_array_equal(d.value(1.45), [3.0, 2.0])
    np.testing.assert_array_equal(d.value(2.0), [3.0, 3.0])


# ---- telemetry ----------------------------------------------------------------------------


def test_sample_grid_tolerance_is_1_ns():
    tel = MudPulseTelemetry(period=10.0, latency=0.0)
    assert [w.sample_time for w in tel.update(0.0, 300.0, 0.01, 0.01)] == [0.0]
    assert tel.update(10.0 - 1.5e-9, 301.0, 0.01, 0.01) == []
    (word,) = tel.update(10.0 - 0.5e-9, 302.0, 0.01, 0.01)
    assert word.sample_time == 10.0 - 0.5e-9 and word.p_bit == 302.0 and word.sequence == 1
    # the next sample is on the grid point after it, not again at 10
    assert tel.update(10.0, 303.0, 0.01, 0.01) == []
    assert len(tel.update(20.0, 304.0, 0.01, 0.01)) == 1


def test_after_a_gap_the_next_sample_is_the_next_grid_point():
    tel = MudPulseTelemetry(period=10.0, latency=0.0)
    tel.update(0.0, 300.0, 0.01, 0.01)
    # 15 ns before a grid point counts as before it (1e-9 of a period is the tolerance)
    assert len(tel.update(20.0 - 1.5e-8, 300.0, 0.01, 0.01)) == 1
    assert len(tel.update(20.0, 300.0, 0.01, 0.01)) == 1
    # 5 ns before a grid point counts as on it
    assert len(tel.update(40.0 - 5e-9, 300.0, 0.01, 0.01)) == 1
    assert tel.update(40.0, 300.0, 0.01, 0.01) == []
    assert len(tel.update(50.0, 300.0, 0.01, 0.01)) == 1


def test_word_arrives_after_the_latency_within_1_ns():
    tel = MudPulseTelemetry(period=10.0, latency=3.0)
    assert tel.update(0.0, 300.0, 0.012, 0.01) == []
    assert tel.update(3.0 - 1.5e-9, 300.0, 0.01, 0.01) == []
    (word,) = tel.update(3.0 - 0.5e-9, 300.0, 0.01, 0.01)
    assert (word.sequence, word.sample_time, word.arrival_time, word.p_bit, word.q_bit) == (
        0, 0.0, 3.0, 300.0, 0.012)


def test_sampling_needs_at_least_min_flow():
    tel = MudPulseTelemetry(period=1.0, latency=0.5, min_flow=0.002)
    tel.update(0.0, 300.0, 0.002, 0.002)  # exactly min_flow: flowing
    assert [w.sample_time for w in tel.update(0.5, 300.0, 0.002, 0.002)] == [0.0]
    tel.update(1.0, 300.0, 0.002, 0.0019)  # below: no word
    assert tel.update(1.5, 300.0, 0.002, 0.01) == [] and tel.lost == 0
    tel.update(2.0, 300.0, 0.002, 0.01)  # sampled, then lost to a pump stop in transit
    assert tel.update(2.2, 300.0, 0.002, 0.0) == [] and tel.lost == 1
    tel.update(3.0, 300.0, 0.002, 0.01)  # flow back: sampling resumes, the count goes on
    (word,) = tel.update(3.5, 300.0, 0.002, 0.01)
    assert word.sequence == 2 and tel.lost == 1


def test_disabled_telemetry_sends_nothing_and_loses_nothing():
    tel = MudPulseTelemetry(period=1.0, latency=0.0, enabled=False)
    for k in range(30):
        assert tel.update(k * 0.1, 300.0, 0.01, 0.01) == []
    tel.configure(1.0, 0.0, 0.002, True)
    assert len(tel.update(3.0, 300.0, 0.01, 0.01)) == 1


def test_configuration_checks():
    MudPulseTelemetry(period=0.5, latency=0.0, min_flow=0.0)  # zero latency and min_flow: valid
    for kwargs, message in (
            ({"period": 0.0}, r"^telemetry period must be positive, got 0.0$"),
            ({"period": math.nan}, r"^telemetry period must be positive"),
            ({"latency": -1.0}, r"^telemetry latency must be >= 0, got -1.0$"),
            ({"latency": math.inf}, r"^telemetry latency must be >= 0"),
            ({"min_flow": -0.001}, r"^telemetry min_flow must be >= 0, got -0.001$"),
            ({"min_flow": math.inf}, r"^telemetry min_flow must be >= 0")):
        with pytest.raises(ValueError, match=message):
            MudPulseTelemetry(**kwargs)
    tel = MudPulseTelemetry()
    tel.configure(5.0, 1.0, 0.003, False)
    assert (tel.period, tel.latency, tel.min_flow, tel.enabled) == (5.0, 1.0, 0.003, False)


def test_the_1_ns_tolerance_is_inclusive():
    tel = MudPulseTelemetry(period=10.0, latency=3.0)
    tel.update(0.0, 300.0, 0.01, 0.01)
    # 3 − 1e-9 + 1e-9 == 3 and 10 − 1e-9 + 1e-9 == 10 exactly: on the tolerance's edge
    assert [w.sample_time for w in tel.update(3.0 - 1e-9, 300.0, 0.01, 0.01)] == [0.0]
    assert tel.update(10.0 - 1e-9, 300.0, 0.01, 0.01) == []
    assert [w.sequence for w in tel.update(13.0, 300.0, 0.01, 0.01)] == [1]


def test_lost_words_add_up_over_several_stops():
    tel = MudPulseTelemetry(period=1.0, latency=0.5)
    for t_stop in (0.0, 1.0, 2.0):
        tel.update(t_stop, 300.0, 0.01, 0.01)  # sampled ...
        tel.update(t_stop + 0.2, 300.0, 0.01, 0.0)  # ... and lost in transit
    assert tel.lost == 3


def test_default_settings_and_words_are_immutable():
    tel = MudPulseTelemetry()
    assert (tel.period, tel.latency, tel.min_flow, tel.enabled) == (10.0, 3.0, 0.002, True)
    (word,) = MudPulseTelemetry(latency=0.0).update(0.0, 300.0, 0.01, 0.01)
    with pytest.raises(AttributeError):
        word.p_bit = 0.0


def test_batch_takes_scalar_and_per_run_pushes_together():
    d = InputDelay(np.array([0.1, 0.9]), 0.0)
    d.push(0.0, 0.5)  # one opening for every run
    d.push(0.2, np.array([0.7, 0.8]))  # one per run
    np.testing.assert_array_equal(d.value(0.15), [0.5, 0.0])
    np.testing.assert_array_equal(d.value(0.35), [0.7, 0.0])
    np.testing.assert_array_equal(d.value(1.15), [0.7, 0.8])


def test_tau_made_per_run_after_a_single_delay_keeps_what_was_released():
    d = InputDelay(0.5, 0.0)
    d.push(0.0, 1.0)
    d.push(0.3, 2.0)
    assert d.value(0.6) == 1.0  # the first push released, the second not yet
    d.tau = np.array([0.1, 0.9])
    np.testing.assert_array_equal(d.value(0.65), [2.0, 1.0])


def test_batch_queue_keeps_only_what_some_run_still_waits_for():
    d = InputDelay(np.array([0.0, 0.5]), 0.0)
    for k in range(2000):  # a command every 50 ms for 100 s
        d.push(0.05 * k, float(k))
        d.value(0.05 * k)
    assert len(d._queue) <= 11  # 0.5 s of commands, not the whole run
    np.testing.assert_array_equal(d.value(0.05 * 1999), [1999.0, 1989.0])
