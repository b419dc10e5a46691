"""The estimator as the rig runs it: parameters, scheduled changes, telemetry correction.

Shared by the ROS estimator node and the offline simulation. :meth:`EstimatorRuntime.process`
handles one top-side sample: first the changes due at its time, then the telemetry words that
arrived with it, then the estimator step, always in this order.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import NamedTuple

from mpd_common.batch import all_finite
from mpd_common.changes import AppliedChange
from mpd_common.runtime import RuntimeBase
from mpd_common.validation import check_input_limits, field_problem, input_limits

from .estimator import BottomholeEstimator, Estimate, check_stable
from .params import EstimatorParams
from .specs import CORE_NAMES, SPECS
from .telemetry_correction import TelemetryBiasCorrector


class CorrectedEstimate(NamedTuple):
    """The estimate published for one sample: eq. (5) output plus the telemetry correction."""

    t: float
    p_bit: float  #: p̄_bit including the correction (bar)
    q_bit: float  #: q̄_bit (m³/s)
    correction: float  #: telemetry bias correction included in p_bit (bar)
    telemetry_age: float  #: time since the downhole sample of the last word used (s), NaN
    raw: Estimate
    #: False while warming up after a (re)initialisation mid-run: the adaptive states start
    #: from an assumed equilibrium and need time to converge, so the estimate is not used
    valid: bool = True


class EstimatorStep(NamedTuple):
    """Result of processing one sample: changes applied first, the estimate, telemetry used."""

    applied: tuple[AppliedChange, ...]
    estimate: CorrectedEstimate
    telemetry_used: tuple[bool, ...]


class EstimatorRuntime(RuntimeBase):
    """A :class:`BottomholeEstimator` with validated live parameters and telemetry correction."""

    node = "estimator"

    def __init__(self, overrides: Mapping[str, object] = ()) -> None:
        super().__init__(SPECS.values(), overrides)
        self._t = 0.0
        self._reset_pending = False
        self._warm_until = -math.inf  # sim time until which the estimate is warming up
        self.T = float(self.params["sample_time"])
        self.estimator = BottomholeEstimator(self._core_params(self.params.values), self.T)
        self.corrector = TelemetryBiasCorrector(self.T, float(self.params["telemetry_blend_time"]),
                                                float(self.params["telemetry_history"]),
                                                bool(self.params["telemetry_correction"]))

    @property
    def t(self) -> float:
        """Sim time of the last processed sample (s)."""
        return self._t

    @staticmethod
    def _core_params(values: Mapping[str, object]) -> EstimatorParams:
        return EstimatorParams(**{n: float(values[n]) for n in CORE_NAMES})

    def set_parameter(self, name: str, value: object, ramp_time: float | None = None,
                      source: str = "") -> AppliedChange:
        """Validate and apply a change now; raise (nothing changed) if refused.

        Gain, filter and bound changes keep the estimator's state (no transient); a set that
        would make the sampled estimator unstable is refused with the reason. Switching
        ``telemetry_correction`` blends the correction in or out (no step in p̄_bit). ``reset``
        re-initialises the estimator from the next measurement.
        """
        if ramp_time:
            raise ValueError(f"estimator parameter {name} cannot be ramped")
        new = self.params.validated(name, value)
        old = self.params[name]
        if name in CORE_NAMES:
            trial = dict(self.params.values)
            trial[name] = new
            core = self._core_params(trial)
            check_stable(core, self.T)
            self.estimator.set_params(core)
        elif name == "telemetry_blend_time":
            self.corrector.set_blend_time(float(new))
        elif name == "telemetry_correction":  # blended in or out over telemetry_blend_time
            self.corrector.enabled = bool(new)
        elif name in ("p_envelope_min", "p_envelope_max"):
            check_input_limits({**self.params.values, name: new})
        elif name == "reset" and new:
            self._reset_pending = True
            new = False  # a trigger: it reads false again once taken
        self.params.values[name] = new
        return AppliedChange(self.t, self.node, name, old, True if name == "reset" else new,
                             0.0, source)

    def reset(self, p_pump: float, q_pump: float) -> None:
        """Re-initialise from a measurement (bar, m³/s) and forget the telemetry correction."""
        self.estimator.reset(p_pump, q_pump)
        self.corrector.reset()

    def topside_problem(self, p_pump: float, p_choke: float, q_pump: float, q_choke: float,
                        q_back: float, z_c: float) -> str:
        """Why a top-side sample (bar, m³/s, opening) must be refused ("" if it can be used)."""
        pressure, flow = input_limits(self.params.values)
        (p_lo, p_hi), (q_lo, q_hi) = pressure, flow
        if (p_lo <= p_pump <= p_hi and p_lo <= p_choke <= p_hi and q_lo <= q_pump <= q_hi
                and q_lo <= q_choke <= q_hi and q_lo <= q_back <= q_hi and 0.0 <= z_c <= 1.0):
            return ""  # the common case, fast (NaN fails every comparison)
        return field_problem(
            {"p_pump": p_pump, "p_choke": p_choke, "q_pump": q_pump, "q_choke": q_choke,
             "q_back": q_back, "z_c": z_c},
            {"p_pump": pressure, "p_choke": pressure, "q_pump": flow, "q_choke": flow,
             "q_back": flow, "z_c": (0.0, 1.0)})

    def telemetry_problem(self, p_bit: float, q_bit: float) -> str:
        """Why a telemetry word (bar, m³/s) must be refused ("" if it can be used)."""
        pressure, flow = input_limits(self.params.values)
        return field_problem({"p_bit": p_bit, "q_bit": q_bit},
                             {"p_bit": pressure, "q_bit": flow})

    def stale(self, now: float) -> bool:
        """True when no sample has come for longer than topside_timeout at sim time now (s)."""
        return self.estimator.initialised and now - self._t > self.params["topside_timeout"]

    def process(self, t: float, p_pump: float, q_pump: float,
                telemetry: Iterable[tuple[float, float]] = ()) -> EstimatorStep:
        """One sample at t (s): due changes, arrived telemetry (downhole time, p_bit), estimate.

        After a gap longer than topside_timeout the estimator re-initialises from this
        sample (its state is stale); the telemetry correction is kept. After any
        re-initialisation mid-run (a restarted node, a reset, a gap) the estimate is marked
        invalid for warmup_time while the adaptive states converge.
        """
        resumed = self.stale(t)
        fresh = not self.estimator.initialised
        self._t = t
        applied = self.apply_due(t)
        if self._reset_pending:
            self._reset_pending = fresh = False
            self.reset(p_pump, q_pump)
            self._warm_until = t + float(self.params["warmup_time"])
        elif resumed:
            self.estimator.reset(p_pump, q_pump)
        if (fresh and t > 0.0) or resumed:  # a start mid-run (a restart) or after a gap
            self._warm_until = t + float(self.params["warmup_time"])
        used = tuple(self.telemetry(sample_time, p_bit) for sample_time, p_bit in telemetry)
        raw = self.estimator.step(p_pump, q_pump)
        correction = self.corrector.record(t, raw.p_bit)
        age = t - self.corrector.last_sample_time
        estimate = CorrectedEstimate(t, raw.p_bit + correction, raw.q_bit, correction, age, raw,
                                     t >= self._warm_until)
        return EstimatorStep(tuple(applied), estimate, used)

    def telemetry(self, sample_time: float, p_bit: float) -> bool:
        """Use a telemetry word (downhole time in s, p_bit in bar); False if it was unusable."""
        if not (math.isfinite(sample_time) and all_finite(p_bit)):
            return False
        return self.corrector.telemetry(sample_time, p_bit)
