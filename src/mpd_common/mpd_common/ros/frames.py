"""Frame messages (TopsideFrame, BottomholeTruthFrame, BottomholeEstimateFrame): building one
from per-sample columns, and reading its samples back.

A frame carries the plant samples of one control period, oldest first, as one array per
field; every array has the same length and the newest sample is the last element. Example,
the newest top-side sample of a frame as a controller would take it::

    sample = newest(frame)  # {"step": 1234, "t": 12.34, "p_pump": 91.5, ...}
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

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
