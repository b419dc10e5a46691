"""Applied parameter changes, the record every path into a core produces."""

from __future__ import annotations

from dataclasses import dataclass

from .parameters import Value


@dataclass(frozen=True)
class AppliedChange:
    """A parameter change that took effect at sim time t (s)."""

    t: float
    node: str
    parameter: str
    old: Value
    new: Value
    ramp_time: float = 0.0
    source: str = ""

    def __str__(self) -> str:
        ramp = f" over {self.ramp_time:g} s" if self.ramp_time > 0.0 else ""
        via = f" ({self.source})" if self.source else ""
        return (f"t={self.t:.3f}s {self.node}.{self.parameter}: {self.old!r} -> "
                f"{self.new!r}{ramp}{via}")
