"""What the rig's three runtimes share: live parameters, scheduled changes, the current time.

A runtime is a core (plant, estimator or controller) plus its validated parameters and an
:class:`~mpd_common.schedule.EventSchedule`. Every way into its state (a parameter set, an
event on the event topic, a scenario file) ends in :meth:`RuntimeBase.set_parameter`, either
at once or, scheduled, at the first sample at or after the event's time.

A runtime may drive a batch of N runs at once: ``batch`` gives some core parameters one value
per run (arrays of shape (N,)); those are fixed for the run, every other parameter and every
event is shared by all runs.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping

import numpy as np

from .changes import AppliedChange, exception_reason
from .parameters import ParamSpec, ParamTable, Value
from .schedule import Event, EventSchedule


class RuntimeBase:
    """Base of PlantRuntime, EstimatorRuntime and ControllerRuntime."""

    node = ""

    def __init__(self, specs: Iterable[ParamSpec], overrides: Mapping[str, object],
                 batch: Mapping[str, object] = (), renamed: Mapping[str, str] = ()) -> None:
        self.params = ParamTable(specs, overrides, renamed)
        self.batch = {n: np.asarray(v, dtype=float) for n, v in dict(batch).items()}
        for name, values in self.batch.items():
            spec = self.params.spec(name)
            if spec.type is not float or values.ndim != 1:
                raise ValueError(f"batch values of {name} must be a 1-D array of floats")
            for value in (values.min(), values.max()):
                spec.validate(float(value))
        self.schedule = EventSchedule()

    def value(self, name: str):
        """A parameter's value as the core uses it: the batch's array, else the float."""
        return self.batch[name] if name in self.batch else self.params[name]

    def refuse_batched(self, name: str) -> None:
        """Raise ValueError if ``name`` is varied per run in this batch (fixed for the run)."""
        if name in self.batch:
            raise ValueError(f"{name} is varied per run in this batch and cannot change")

    @property
    def t(self) -> float:
        """Sim time of the current (plant) or last processed (estimator, controller) sample."""
        raise NotImplementedError

    def set_parameter(self, name: str, value: object, ramp_time: float | None = None,
                      source: str = "") -> AppliedChange:
        """Validate and apply a change now; raise ValueError/KeyError, changing nothing."""
        raise NotImplementedError

    def apply_due(self, t: float) -> list[AppliedChange]:
        """Apply the scheduled changes due at t; a refused one is recorded as rejected."""
        applied = []
        for event in self.schedule.due(t):
            try:
                applied.append(self.set_parameter(event.parameter, event.value,
                                                  event.ramp_time, event.source or "event"))
            except (KeyError, ValueError) as exc:
                applied.append(AppliedChange.refused(
                    t, self.node, event.parameter, self.params.values.get(event.parameter),
                    exception_reason(exc), event.ramp_time, event.source or "event"))
        return applied

    def check_change(self, name: str, value: object, ramp_time: float | None = None) -> Value:
        """Validate a change against a copy of the current state; return the typed value."""
        typed = self.params.validated(name, value)
        copy.deepcopy(self).set_parameter(name, typed, ramp_time)
        return typed

    def schedule_change(self, t_apply: float | None, name: str, value: object,
                        ramp_time: float = 0.0, source: str = "event") -> Event:
        """Check a change now and schedule it for sim time t_apply (None: the next sample).

        Refused (ValueError/KeyError, nothing scheduled): unknown or read-only parameters,
        bad values, a time in the past of this runtime.
        """
        typed = self.check_change(name, value, ramp_time)
        when = self.t if t_apply is None else t_apply
        return self.schedule.add(when, self.node, name, typed, ramp_time, source, now=self.t)
