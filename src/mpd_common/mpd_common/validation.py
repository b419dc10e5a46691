"""Checks of incoming samples: finite values inside physical limits, and sane sample times.

Pure functions and a small stateful guard; every rig node runs them on every message before
anything reaches its core. Each returns a reason text ("" when the input is fine), which the
node counts, logs and reports on ``/diagnostics``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

from .parameters import ParamSpec

#: (low, high) limits of named fields, in the fields' units
Limits = Mapping[str, tuple[float, float]]


def field_problem(values: Mapping[str, float], limits: Limits) -> str:
    """Why these values cannot be used ("" if they can): not finite, or outside their limits."""
    for name, value in values.items():
        if not math.isfinite(value):
            return f"{name} = {value!r} is not finite"
        low, high = limits.get(name, (-math.inf, math.inf))
        if not low <= value <= high:
            return f"{name} = {value!r} is outside [{low:g}, {high:g}]"
    return ""


#: the most samples a frame (TopsideFrame, BottomholeEstimateFrame, ...) may hold
MAX_FRAME = 10000
#: the most sim time (s) between a frame's first and last sample: the plant's longest
#: ``frame_period``
MAX_FRAME_SPAN = 1.0


def frame_problem(frame: object, fields: Sequence[str]) -> str:
    """Why a frame message cannot be read at all ("" if its samples can be checked one by
    one): 1..MAX_FRAME samples (``frame.step``), every array in ``fields`` as long, and its
    samples' times ``frame.t`` within MAX_FRAME_SPAN of each other (a plant frame spans at
    most its ``frame_period``, at most 1 s: so a forged frame cannot carry a stream far
    ahead of the receiver's clock under the next-sample rule of :class:`SampleGuard`)."""
    n = len(frame.step)
    if not 1 <= n <= MAX_FRAME:
        return f"a frame must hold 1..{MAX_FRAME} samples, got {n}"
    wrong = [f"{f} ({len(getattr(frame, f))})" for f in fields if len(getattr(frame, f)) != n]
    if wrong:
        return f"the frame has {n} steps, but {', '.join(wrong)} values"
    t = getattr(frame, "t", ())
    if len(t) == n and math.isfinite(span := t[-1] - t[0]) and span > MAX_FRAME_SPAN + 1e-9:
        return (f"the frame spans {span:.3f} s of sim time; a plant frame spans at most "
                f"{MAX_FRAME_SPAN:g} s")
    return ""


class Admission(NamedTuple):
    """What :meth:`SampleGuard.admit` made of a sample."""

    resent: bool  #: the last accepted sample once more: answer it again, do not process it
    refusal: str  #: why the sample is refused ("" when it was taken)


class SampleGuard:
    """Checks the step and time stamp of a stream of plant samples (step k at t = k · period).

    A sample is refused when its step does not match its stamp, when its stamp lies more than
    ``future_tolerance`` seconds ahead of the receiver's clock, or when it goes back in time
    from the last accepted one. The step right after the last accepted one is not held to the
    clock: the stream vouches for its time, and a receiver whose clock lags the stream (after
    a partition its samples' backlog can come back before its /clock does) must still work
    through it. :meth:`admit` also tells a re-sent sample (the last accepted one again, which
    the caller answers again) from a second, different one for that step.
    """

    def __init__(self, period: float, future_tolerance: float = 1.0) -> None:
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"sample period must be > 0, got {period!r}")
        self.period = period
        self.future_tolerance = future_tolerance
        self.last_step: int | None = None
        self.last_t = -math.inf
        self.skipped = 0  #: steps that never came between accepted ones, over the stream

    def problem(self, t: float, step: int, now: float | None = None) -> str:
        """Why sample ``step`` stamped ``t`` (s) must be refused ("" if not).

        ``now`` is the receiver's sim time (s); None when it has no clock yet (no check).
        """
        if not math.isfinite(t):
            return f"stamp {t!r} is not finite"
        expected = step * self.period
        if abs(t - expected) > 0.5 * self.period:
            return (f"step {step} does not match its stamp t = {t:.3f} s (step {step} is at "
                    f"{expected:.3f} s)")
        ahead = "" if self.is_next(step) else self.ahead_of_clock(t, now)
        if ahead:
            return ahead
        if self.last_step is not None and step < self.last_step:
            return f"step {step} goes back from step {self.last_step} (t = {self.last_t:.3f} s)"
        return ""

    def is_next(self, step: int) -> bool:
        """True for the step right after the last accepted one."""
        return self.last_step is not None and step == self.last_step + 1

    def ahead_of_clock(self, t: float, now: float | None) -> str:
        """Why stamp t (s) lies too far ahead of the clock ``now`` (s; None: no clock yet)."""
        if now is not None and t > now + self.future_tolerance:
            return f"stamp t = {t:.3f} s is {t - now:.3f} s ahead of the clock"
        return ""

    def admit(self, t: float, step: int, now: float | None = None, bad: str = "") -> Admission:
        """Classify sample ``step`` stamped t (s) and take it if it is the next one.

        ``bad`` says why its values are unusable ("" if usable): an unusable sample that is
        the next one is still taken (the caller answers it as invalid, in order); one for the
        step already taken is refused.
        """
        if step == self.last_step and t == self.last_t and not bad:
            return Admission(True, "")
        problem = self.problem(t, step, now)
        if not problem and step == self.last_step:
            problem = bad or f"a second, different sample for step {step}"
        if not problem:
            self.accept(t, step)
        return Admission(False, problem)

    def accept(self, t: float, step: int) -> float:
        """Take the sample as the newest one; return the gap since the previous one (s).
        Steps jumped over since the previous one are added to :attr:`skipped`."""
        gap = t - self.last_t
        if self.last_step is not None and step > self.last_step + 1:
            self.skipped += step - self.last_step - 1
        self.last_step, self.last_t = step, t
        return gap


#: the physical envelope of incoming samples, shared by the nodes that check them
INPUT_SPECS = (
    ParamSpec("p_envelope_min", -5.0, "lowest plausible measured or estimated pressure; "
              "samples below are rejected", "bar", -100.0, 100.0),
    ParamSpec("p_envelope_max", 1000.0, "highest plausible measured or estimated pressure; "
              "samples above are rejected", "bar", 10.0, 5000.0),
    ParamSpec("flow_tolerance", 0.002, "how negative a measured flow may be (sensor offset) "
              "before the sample is rejected", "m^3/s", 0.0, 0.1),
    ParamSpec("q_max", 1.0, "highest plausible flow; samples above are rejected", "m^3/s",
              0.01, 10.0),
    ParamSpec("future_tolerance", 1.0, "how far ahead of this node's clock a sample's stamp "
              "may be before it is rejected", "s", 0.05, 60.0),
)


def input_limits(values: Mapping[str, object]) -> tuple[tuple[float, float], tuple[float, float]]:
    """(pressure limits in bar, flow limits in m³/s) from the INPUT_SPECS values."""
    pressure = (float(values["p_envelope_min"]), float(values["p_envelope_max"]))
    flow = (-float(values["flow_tolerance"]), float(values["q_max"]))
    return pressure, flow


def check_input_limits(values: Mapping[str, object]) -> None:
    """Raise ValueError if the INPUT_SPECS values leave no valid pressure range."""
    (low, high), _ = input_limits(values)
    if low >= high:
        raise ValueError(f"p_envelope_min = {low:g} bar must be below p_envelope_max = "
                         f"{high:g} bar")
