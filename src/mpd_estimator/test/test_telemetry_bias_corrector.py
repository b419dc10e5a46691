"""TelemetryBiasCorrector on its own: history, interpolation at the downhole sample time,
the first-order blend towards the latest bias, rejection of words outside the history."""

import math

import pytest
from mpd_estimator.telemetry_correction import TelemetryBiasCorrector


def _filled(times_values, T=0.1, blend=1.0, history=10.0):
    c = TelemetryBiasCorrector(T, blend, history)
    for t, v in times_values:
        c.record(t, v)
    return c


def test_estimate_at_interpolates_between_recorded_samples():
    c = _filled([(0.0, 10.0), (0.1, 20.0), (0.2, 40.0)])
    assert c.estimate_at(0.05) == pytest.approx(15.0)
    assert c.estimate_at(0.125) == pytest.approx(25.0)
    assert c.estimate_at(0.0) == 10.0 and c.estimate_at(0.1) == 20.0 and c.estimate_at(0.2) == 40.0


def test_estimate_at_takes_times_within_1_ns_as_the_sample_and_nothing_beyond():
    c = _filled([(0.0, 10.0), (0.1, 20.0), (0.2, 40.0)])
    assert c.estimate_at(0.1 + 0.5e-9) == 20.0 and c.estimate_at(0.1 - 0.5e-9) == 20.0
    assert c.estimate_at(0.2 + 0.5e-9) == 40.0 and c.estimate_at(-0.5e-9) == 10.0
    assert c.estimate_at(0.2 + 1.5e-9) is None and c.estimate_at(-1.5e-9) is None
    assert c.estimate_at(0.1 + 2e-3) == pytest.approx(20.4)


def test_nothing_recorded_nothing_to_compare():
    c = TelemetryBiasCorrector(0.1, 1.0, 10.0)
    assert c.estimate_at(0.0) is None
    assert not c.telemetry(0.0, 300.0) and c.rejected == 1 and c.used == 0


def test_history_keeps_the_last_history_seconds():
    c = _filled([(k * 0.1, float(k)) for k in range(21)], T=0.1, history=1.0)
    assert c.estimate_at(1.0) == 10.0 and c.estimate_at(2.0) == 20.0  # 1.0 .. 2.0: 11 samples
    assert c.estimate_at(0.95) is None
    # a history shorter than a sample still keeps two samples to interpolate between
    c = _filled([(k * 0.1, float(k)) for k in range(5)], T=0.1, history=0.0)
    assert c.estimate_at(0.35) == pytest.approx(3.5) and c.estimate_at(0.25) is None


def test_word_sets_the_bias_and_the_correction_blends_towards_it():
    T, blend = 0.1, 2.0
    c = TelemetryBiasCorrector(T, blend, 10.0)
    assert c.correction == 0.0 and c.target == 0.0 and math.isnan(c.last_sample_time)
    for k in range(11):
        assert c.record(k * T, 300.0 + k) == 0.0
    assert c.telemetry(0.55, 310.0)  # compared with the estimate then (305.5), not now
    assert (c.target, c.last_sample_time, c.used, c.rejected) == (4.5, 0.55, 1, 0)
    alpha = 1.0 - math.exp(-T / blend)
    for n in range(1, 31):
        got = c.record(1.0 + n * T, 311.0)
        assert got == c.correction == pytest.approx(4.5 * (1.0 - (1.0 - alpha) ** n))
    assert not c.telemetry(-3.0, 310.0)  # older than the history: rejected, bias kept
    assert (c.target, c.last_sample_time, c.used, c.rejected) == (4.5, 0.55, 1, 1)


def test_blend_time_change_and_checks():
    c = TelemetryBiasCorrector(0.01, 5.0, 10.0)
    c.set_blend_time(0.5)
    assert c.blend_time == 0.5
    c.record(0.0, 300.0)
    c.telemetry(0.0, 301.0)
    assert c.record(0.01, 300.0) == pytest.approx(1.0 - math.exp(-0.02))
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match=r"^telemetry blend time must be positive, got "):
            c.set_blend_time(bad)
    assert c.blend_time == 0.5
    with pytest.raises(ValueError, match="blend time"):
        TelemetryBiasCorrector(0.01, 0.0, 10.0)


def test_reset_forgets_history_and_correction():
    c = _filled([(0.0, 10.0), (0.1, 20.0)])
    c.telemetry(0.1, 25.0)
    c.record(0.2, 20.0)
    assert c.correction != 0.0
    c.reset()
    assert c.target == 0.0 and c.correction == 0.0 and math.isnan(c.last_sample_time)
    assert c.estimate_at(0.1) is None
    assert c.record(0.3, 20.0) == 0.0


def test_history_ends_are_inclusive_to_the_1_ns_tolerance():
    c = _filled([(0.5, 10.0), (0.6, 20.0), (0.7, 40.0)])
    assert c.estimate_at(0.5 - 1e-9) == 10.0  # the same expression as the check: on the edge
    assert c.estimate_at(0.7 + 1e-9) == pytest.approx(40.0, abs=1e-6)


def test_a_hair_off_a_sample_interpolates_on_the_right_segment():
    # 1.5 ns is beyond the tolerance: linear interpolation, on the segment that contains t
    c = _filled([(0.0, 10.0), (0.1, 20.0), (0.2, 40.0)])
    assert c.estimate_at(0.1 + 1.5e-9) == pytest.approx(20.0 + 200.0 * 1.5e-9, rel=1e-13)
    assert c.estimate_at(0.2 - 1.5e-9) == pytest.approx(40.0 - 200.0 * 1.5e-9, rel=1e-13)


def test_used_and_rejected_words_are_counted():
    c = _filled([(0.0, 10.0), (0.1, 20.0)])
    for _ in range(3):
        assert c.telemetry(0.05, 16.0)
        assert not c.telemetry(5.0, 16.0)
    assert (c.used, c.rejected) == (3, 3)
