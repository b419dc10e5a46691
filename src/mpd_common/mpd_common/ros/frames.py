"""Frame messages (TopsideFrame, BottomholeTruthFrame, BottomholeEstimateFrame): building one
from per-sample columns, and reading its samples back.

A frame carries the plant samples of one control period, oldest first, as one array per
field; every array has the same length and the newest sample is the last element. Example,
the newest top-side sample of a frame as a controller would take it::

    sample = newest(frame)  # {"step": 1234, "t": 12.34, "p_pump": 91.5, ...}
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple

from ..validation import SampleGuard, frame_problem
from .health import NodeHealth
from .time import to_time_msg


def per_sample_fields(frame: object) -> tuple[str, ...]:
    """The names of a frame's per-sample arrays (every sequence field but the header)."""
    return tuple(name for name, kind in frame.get_fields_and_field_types().items()
                 if kind.startswith("sequence<"))


def make_frame(cls: type, **columns: Sequence) -> object:
    """A frame message of type ``cls`` from per-sample columns (``step``, ``t`` in s, and the
    type's other array fields); header.stamp is the newest sample's time. Scalar fields of
    the type (``dt``, ``status``) may be given as keyword values too."""
    frame = cls()
    for name, values in columns.items():
        setattr(frame, name, values if isinstance(values, (str, float)) else list(values))
    if len(frame.t):
        frame.header.stamp = to_time_msg(frame.t[-1])
    return frame


def samples(frame: object) -> Iterator[dict[str, object]]:
    """The frame's samples, oldest first, each as {field: value}."""
    fields = per_sample_fields(frame)
    columns = [getattr(frame, f) for f in fields]
    for i in range(len(frame.step)):
        yield {f: c[i] for f, c in zip(fields, columns, strict=True)}


def newest(frame: object) -> dict[str, object]:
    """The frame's newest sample as {field: value}; IndexError for an empty frame."""
    fields = per_sample_fields(frame)
    return {f: getattr(frame, f)[-1] for f in fields}


class FrameAdmission(NamedTuple):
    """What :func:`admit_frame` made of an incoming frame."""

    taken: list[tuple[int, str]]  #: (index, why unusable or "") of each sample taken, in order
    resent: bool  #: its newest sample is the last one taken before: answer it again


def admit_frame(frame: object, fields: Sequence[str], guard: SampleGuard, health: NodeHealth,
                topic: str, what: tuple[str, str], problem: Callable[[int], str]
                ) -> FrameAdmission:
    """Check a frame and each of its samples as a rig node receives them.

    A frame whose arrays do not agree (``fields``, see :func:`frame_problem`), or whose
    ``dt`` (a top-side frame's) is not the guard's sample period, is refused whole. Each
    sample then goes through ``guard`` (step against stamp, order, time); ``problem(i)``
    says why sample i's values are unusable ("" if usable). Refusals and unusable samples
    are counted and logged on ``health``, named by ``what``: the frame's name and a format
    for a sample's, e.g. ("top-side frame", "top-side sample {}"). An unusable sample that
    is the next one is still taken, so the caller answers it as invalid, in order. Samples
    that never came (a jump in the step numbers: lost on the way, or dropped by the node's
    own queue while it fell behind) are logged with their steps.
    """
    frame_name, sample_name = what
    whole = frame_problem(frame, fields)
    dt = getattr(frame, "dt", None)  # a top-side frame's sample period
    if not whole and dt is not None and not math.isclose(dt, guard.period, rel_tol=1e-9):
        whole = f"its dt = {dt!r} s, but this node takes samples every {guard.period:g} s"
    if whole:
        health.reject(topic, frame_name, whole)
        return FrameAdmission([], False)
    now = health.now()
    taken, resent, never = [], False, []
    for i, (step, t) in enumerate(zip(frame.step, frame.t, strict=True)):
        bad = problem(i)
        previous, skipped = guard.last_step, guard.skipped
        admission = guard.admit(t, step, now, bad)
        if guard.skipped > skipped:
            never.append(f"{previous + 1}..{step - 1}")
        if admission.resent:
            resent = i == len(frame.step) - 1
            continue
        if admission.refusal:
            health.reject(topic, sample_name.format(step), admission.refusal)
            continue
        if bad:
            health.reject(topic, sample_name.format(step), bad)
        else:
            health.accept(topic, t)
        taken.append((i, bad))
    if never:
        health.node.get_logger().warning(
            f"samples {', '.join(never)} never arrived on {health.node.resolve_topic_name(topic)}"
            f" ({guard.skipped} so far): lost on the way, or dropped by this node's queue while "
            f"it fell behind", throttle_duration_sec=5.0)
    return FrameAdmission(taken, resent)
