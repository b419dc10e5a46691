"""Applied parameter changes, the record every path into a core produces."""

from __future__ import annotations

from dataclasses import dataclass

from .parameters import Value


def exception_reason(exc: Exception) -> str:
    """The reason text of a refusal: a KeyError's message without the quotes its str() adds,
    any other message as it is."""
    return str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)


@dataclass(frozen=True)
class AppliedChange:
    """A parameter change that took effect (or was refused) at sim time t (s)."""

    t: float
    node: str
    parameter: str
    old: Value
    new: Value
    ramp_time: float = 0.0
    source: str = ""
    reason: str = ""  #: why it was refused; empty when it took effect

    @property
    def accepted(self) -> bool:
        """True when the change took effect."""
        return not self.reason

    @classmethod
    def refused(cls, t: float, node: str, parameter: str, old: Value | None, reason: str,
                ramp_time: float = 0.0, source: str = "") -> AppliedChange:
        """The record of a refused change (nothing changed)."""
        return cls(t, node, parameter, old, None, ramp_time, source, reason or "refused")

    def __str__(self) -> str:
        ramp = f" over {self.ramp_time:g} s" if self.ramp_time > 0.0 else ""
        via = f" ({self.source})" if self.source else ""
        if not self.accepted:
            return (f"t={self.t:.3f}s {self.node}.{self.parameter}: refused{via}: "
                    f"{self.reason}")
        return (f"t={self.t:.3f}s {self.node}.{self.parameter}: {self.old!r} -> "
                f"{self.new!r}{ramp}{via}")
