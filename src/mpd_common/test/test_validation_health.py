"""Input checks, latching alarms, the operating window."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mpd_common.health import Alarms, InputHealth
from mpd_common.validation import SampleGuard, field_problem
from mpd_common.window import OperatingWindow

LIMITS = {"p": (0.0, 100.0), "q": (-0.001, 1.0)}


def test_field_problem_names_the_field_and_the_limit():
    assert field_problem({"p": 50.0, "q": 0.0}, LIMITS) == ""
    assert field_problem({"p": math.nan}, LIMITS) == "p = nan is not finite"
    assert field_problem({"p": math.inf}, LIMITS) == "p = inf is not finite"
    assert field_problem({"q": -0.5}, LIMITS) == "q = -0.5 is outside [-0.001, 1]"


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_field_problem_accepts_exactly_the_finite_values_inside(value):
    ok = math.isfinite(value) and 0.0 <= value <= 100.0
    assert (field_problem({"p": value}, LIMITS) == "") == ok


def test_sample_guard_checks_step_against_stamp_order_and_future():
    g = SampleGuard(0.01, future_tolerance=1.0)
    assert g.problem(0.5, 50, now=0.5) == ""
    g.accept(0.5, 50)
    assert "does not match" in g.problem(0.7, 50, now=1.0)
    assert "does not match" in g.problem(0.5, 10**9, now=1.0)
    assert "goes back" in g.problem(0.3, 30, now=1.0)
    assert "ahead of the clock" in g.problem(5.0, 500, now=1.0)
    assert g.problem(5.0, 500, now=None) == ""  # no clock yet: no future check
    assert "not finite" in g.problem(math.nan, 0, now=1.0)
    assert g.accept(0.6, 60) == pytest.approx(0.1)
    with pytest.raises(ValueError):
        SampleGuard(0.0)


def test_sample_guard_does_not_hold_the_next_sample_to_a_lagging_clock():
    g = SampleGuard(0.01, future_tolerance=1.0)
    g.accept(31.0, 3100)
    # the clock stood at 30 s through a partition; the stream's backlog comes back first
    assert g.admit(31.01, 3101, now=30.0) == (False, "") and g.last_step == 3101
    assert g.is_next(3102) and not g.is_next(3103) and not SampleGuard(0.01).is_next(0)
    assert "1.030 s ahead of the clock" in g.admit(31.03, 3103, now=30.0).refusal  # a gap
    assert "ahead of the clock" in g.problem(1000.0, 100000, now=30.0)
    assert "does not match" in g.problem(40.0, 3102, now=30.0)  # the next step, but not its time


def test_alarms_latch_and_report_changes_only():
    a = Alarms()
    assert a.set("x", False) is None
    raised = a.set("x", True, "why", Alarms.ERROR, 1.0, 2.0)
    assert raised.active and raised.message == "why" and a.level == Alarms.ERROR
    assert a.set("x", True) is None
    assert a.set("x", False).active is False and a.level == 0


def test_input_health_counts_and_ages():
    h = InputHealth()
    assert h.age("topside", 1.0) == math.inf
    h.accept("topside", 1.0)
    assert h.reject("topside", "nan") == 1 and h.reject("topside", "nan") == 2
    assert h.age("topside", 1.5) == pytest.approx(0.5) and h.last_reason["topside"] == "nan"
    assert h.age("topside", 0.9) == 0.0  # the node's clock behind the stream's stamps


def test_operating_window_clamps_and_classifies():
    w = OperatingWindow(300.0, 360.0, 5.0)
    assert w.clamp(400.0) == 355.0 and w.clamp(250.0) == 305.0 and w.clamp(330.0) == 330.0
    assert w.violation(299.0) == "below_pore" and w.violation(361.0) == "above_frac"
    assert w.violation(330.0) == ""
    with pytest.raises(ValueError, match="empty"):
        OperatingWindow(300.0, 305.0, 5.0)


def test_sample_guard_admits_the_next_sample_and_tells_re_sends_from_second_samples():
    g = SampleGuard(0.01)
    assert g.admit(0.5, 50) == (False, "") and g.last_step == 50
    assert g.admit(0.5, 50) == (True, "")  # re-sent: answer again
    assert g.admit(0.5, 50, bad="p = nan is not finite") == (False, "p = nan is not finite")
    assert g.admit(0.51, 51, bad="p = nan") == (False, "") and g.last_step == 51
    assert "goes back" in g.admit(0.4, 40).refusal and g.last_step == 51
    assert "ahead of the clock" in g.admit(9.0, 900, now=1.0).refusal
    assert g.ahead_of_clock(9.0, None) == ""


def test_sample_guard_counts_the_steps_that_never_came():
    g = SampleGuard(0.01)
    for k in (0, 1, 2):
        g.admit(0.01 * k, k)
    assert g.skipped == 0
    g.admit(0.05, 5)  # 3 and 4 never came
    assert g.skipped == 2
    g.admit(0.05, 5)  # a re-send
    g.admit(0.02, 2)  # refused: goes back
    g.admit(9.0, 900, now=1.0)  # refused: ahead of the clock
    assert g.skipped == 2 and g.last_step == 5
    g.admit(0.06, 6)
    g.admit(0.1, 10, bad="p = nan")  # unusable but taken: 7..9 never came
    assert g.skipped == 5
