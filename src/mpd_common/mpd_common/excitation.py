"""Test signals added to the plant input for the benchmark's margin tests T6/T7.

The benchmark adds a small linear chirp to the choke opening and identifies the loop from the
recorded input and output between 0.01 and 1 Hz. Two kinds, both of peak ``amplitude``
(opening), zero before ``start`` and after ``start + duration``:

* ``multisine``: Σ_k sin(2π f_k s + φ_k), s = t − start, scaled to the peak amplitude, on the
  lines f_k = k/P of a period P (default 1/f_min) within [f_min, f_max]; the phases are
  Schroeder's (φ_k = −π k(k − 1)/n, a low crest factor) or, with ``seed``, uniform random.
  Over whole periods the DFT at the lines is exact (no leakage).
* ``chirp``: sin(2π (f_min s + (f_max − f_min) s²/(2 D))), the benchmark's linear sweep from
  f_min to f_max over D = ``duration`` (required).

Pure numpy; ``value`` takes a float (one run) or an array (a batch of runs, or recorded sample
times).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

KINDS = ("multisine", "chirp")
_KEYS = {"kind", "amplitude", "f_min", "f_max", "start", "duration", "period", "seed"}
_PEAK_GRID = 64  #: grid points per period of f_max over which the multisine peak is found
_AMPLITUDE_MAX = 0.5  #: largest peak amplitude (opening): a test signal, not a manoeuvre


class ExcitationError(ValueError):
    """An excitation spec that cannot be used; ``key`` names the offending entry ("" for the
    spec as a whole)."""

    def __init__(self, key: str, why: str) -> None:
        super().__init__(f"{key}: {why}" if key else why)
        self.key = key
        self.why = why


@dataclass(frozen=True)
class Excitation:
    """An additive excitation d(t) of the choke opening (benchmark T6/T7)."""

    kind: str  #: "multisine" or "chirp"
    amplitude: float  #: peak |d| (opening)
    f_min: float  #: lowest frequency (Hz)
    f_max: float  #: highest frequency (Hz)
    start: float = 0.0  #: sim time at which the signal starts (s)
    duration: float = math.inf  #: how long it lasts (s); the chirp's sweep time
    period: float = 0.0  #: multisine period P (s); 0: 1/f_min
    seed: int | None = None  #: multisine phases: None Schroeder's, else random from this seed
    _lines: np.ndarray = field(init=False, repr=False, compare=False)
    _phases: np.ndarray = field(init=False, repr=False, compare=False)
    _scale: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ExcitationError("kind", f"expected one of {list(KINDS)}, got {self.kind!r}")
        for key in ("amplitude", "f_min", "f_max", "start", "period"):
            if not math.isfinite(getattr(self, key)):
                raise ExcitationError(key, f"must be finite, got {getattr(self, key)!r}")
        if not 0.0 < self.amplitude <= _AMPLITUDE_MAX:
            raise ExcitationError("amplitude", f"must be in (0, {_AMPLITUDE_MAX}] (peak "
                                               f"opening), got {self.amplitude}")
        if self.f_min <= 0.0:
            raise ExcitationError("f_min", f"must be positive, got {self.f_min} Hz")
        if self.f_max <= self.f_min:
            raise ExcitationError("f_max", f"must be above f_min = {self.f_min} Hz, got "
                                           f"{self.f_max} Hz")
        if self.start < 0.0:
            raise ExcitationError("start", f"must be >= 0, got {self.start} s")
        if not self.duration > 0.0:
            raise ExcitationError("duration", f"must be positive, got {self.duration} s")
        if self.kind == "chirp":
            self._chirp_checks()
            lines, phases, scale = np.empty(0), np.empty(0), self.amplitude
        else:
            lines, phases, scale = self._multisine()
        object.__setattr__(self, "_lines", lines)
        object.__setattr__(self, "_phases", phases)
        object.__setattr__(self, "_scale", scale)

    def _chirp_checks(self) -> None:
        if math.isinf(self.duration):
            raise ExcitationError("duration", "a chirp needs its sweep time (s)")
        for key in ("period", "seed"):
            if getattr(self, key) not in (0.0, None):
                raise ExcitationError(key, "only for a multisine")

    def _multisine(self) -> tuple[np.ndarray, np.ndarray, float]:
        if self.period and self.period * self.f_min < 1.0 - 1e-9:
            raise ExcitationError("period", f"must be at least 1/f_min = {1 / self.f_min:g} s "
                                            f"(the line spacing 1/period <= f_min), got "
                                            f"{self.period} s")
        if self.seed is not None and (isinstance(self.seed, bool) or
                                      not isinstance(self.seed, int) or self.seed < 0):
            raise ExcitationError("seed", f"expected an integer >= 0, got {self.seed!r}")
        k = np.arange(math.ceil(self.f_min * self.P - 1e-9),
                      math.floor(self.f_max * self.P + 1e-9) + 1)
        if len(k) < 2:
            raise ExcitationError("f_max", f"[f_min, f_max] holds {len(k)} line(s) of the "
                                           f"period {self.P:g} s; at least 2 are needed")
        n = len(k)
        if self.seed is None:
            phases = -math.pi * np.arange(n) * (np.arange(n) - 1) / n
        else:
            phases = np.random.default_rng(self.seed).uniform(-math.pi, math.pi, n)
        lines = k / self.P
        s = np.arange(round(_PEAK_GRID * self.f_max * self.P)) / (_PEAK_GRID * self.f_max)
        peak = np.max(np.abs(np.sin(2 * math.pi * np.outer(lines, s) + phases[:, None])
                             .sum(axis=0)))
        return lines, phases, self.amplitude / peak

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> Excitation:
        """An excitation from a scenario's ``excitation`` mapping (ExcitationError if bad)."""
        unknown = set(data) - _KEYS
        if unknown:
            raise ExcitationError(sorted(unknown, key=str)[0],
                                  f"unknown key; expected one of {sorted(_KEYS)}")
        for key in ("kind", "amplitude", "f_min", "f_max"):
            if key not in data:
                raise ExcitationError("", f"missing required key {key!r}")
        values: dict[str, object] = {"kind": data["kind"]}
        for key in ("amplitude", "f_min", "f_max", "start", "duration", "period"):
            if key in data:
                value = data[key]
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise ExcitationError(key, f"expected a number, got {value!r}")
                values[key] = float(value)
        if "seed" in data:
            values["seed"] = data["seed"]
        return cls(**values)

    def as_mapping(self) -> dict[str, object]:
        """The spec as a scenario writes it (keys left at their defaults omitted)."""
        out: dict[str, object] = {"kind": self.kind, "amplitude": self.amplitude,
                                  "f_min": self.f_min, "f_max": self.f_max,
                                  "start": self.start}
        if math.isfinite(self.duration):
            out["duration"] = self.duration
        if self.kind == "multisine":
            out["period"] = self.P
            if self.seed is not None:
                out["seed"] = self.seed
        return out

    @property
    def P(self) -> float:
        """The multisine's period (s)."""
        return self.period or 1.0 / self.f_min

    @property
    def lines(self) -> np.ndarray:
        """The multisine's frequencies f_k (Hz); empty for a chirp."""
        return self._lines.copy()

    @property
    def end(self) -> float:
        """Sim time at which the signal stops (s; inf: never)."""
        return self.start + self.duration

    def value(self, t):
        """d(t) (opening) at sim time t (s): a float or an array of times."""
        s = np.asarray(t, dtype=float) - self.start
        on = (s >= 0.0) & (s <= self.duration)
        if self.kind == "chirp":
            phase = self.f_min * s + 0.5 * (self.f_max - self.f_min) / self.duration * s * s
            d = self._scale * np.sin(2.0 * math.pi * phase)
        else:
            arg = 2.0 * math.pi * np.multiply.outer(s, self._lines) + self._phases
            d = self._scale * np.sin(arg).sum(axis=-1)
        d = np.where(on, d, 0.0)
        return float(d) if np.ndim(d) == 0 else d
