"""Assembling the rig's message streams, by plant step, into offline-style time series columns.

Used by the live monitor and by the bag reader, so a ROS run (live or recorded) and an offline
``mpd-sim`` run have the same columns (:data:`mpd_rig.simulation.COLUMNS`). Command and
controller-state values are held between control instants, as the offline run holds them.
It takes the frames the rig publishes (TopsideFrame, BottomholeTruthFrame,
BottomholeEstimateFrame: every sample of a control period) and the per-sample messages of
bags recorded before the frames (TopsideMeasurement, ...).
"""

from __future__ import annotations

import math

import numpy as np
from mpd_common.ros.time import from_time_msg
from mpd_interfaces.msg import (
    BottomholeEstimate,
    BottomholeEstimateFrame,
    BottomholeTruth,
    BottomholeTruthFrame,
    ChokeCommand,
    ControllerState,
    TopsideFrame,
    TopsideMeasurement,
)

from .simulation import COLUMNS

_NAN = math.nan
_HELD = ("r", "u_c", "p_bit_hat", "omega_hat", "theta_hat", "sigma_hat", "eta_hat",
         "saturated", "mode")
#: the columns each sample stream fills (message field names = column names)
_TOPSIDE = ("q_pump", "p_choke", "p_pump", "q_choke", "q_back", "z_c")
_TRUTH = ("p_bit", "q_bit")
_ESTIMATE = ("p_bit_est", "q_bit_est", "zeta_est", "p_bit_correction")


class RunAssembler:
    """Collects samples by step; :meth:`columns` returns them as arrays."""

    def __init__(self) -> None:
        self.rows: dict[int, dict[str, float]] = {}
        self.commands: dict[int, tuple[float, float, float]] = {}
        self.states: dict[int, ControllerState] = {}
        self.received = 0
        self._handlers = {TopsideFrame: self._frame(_TOPSIDE),
                          BottomholeTruthFrame: self._frame(_TRUTH),
                          BottomholeEstimateFrame: self._frame(_ESTIMATE),
                          TopsideMeasurement: self._sample(_TOPSIDE),
                          BottomholeTruth: self._sample(_TRUTH),
                          BottomholeEstimate: self._sample(_ESTIMATE),
                          ChokeCommand: self._command, ControllerState: self._state}

    def add(self, msg) -> bool:
        """Take one message of a sample stream; False if its type is not one of them."""
        handler = self._handlers.get(type(msg))
        if handler is None:
            return False
        self.received += 1
        handler(msg)
        return True

    def _frame(self, fields: tuple[str, ...]):
        """A handler taking a frame's samples into their rows."""
        def take(m) -> None:
            columns = [getattr(m, f) for f in fields]
            rows = self.rows
            for i, (step, t) in enumerate(zip(m.step, m.t, strict=True)):
                row = rows.get(step)
                if row is None:
                    row = rows[step] = {"t": t}
                for name, column in zip(fields, columns, strict=True):
                    row[name] = column[i]
        return take

    def _sample(self, fields: tuple[str, ...]):
        """A handler taking one per-sample message (bags recorded before the frames)."""
        def take(m) -> None:
            row = self.rows.get(m.step)
            if row is None:
                row = self.rows[m.step] = {"t": from_time_msg(m.header.stamp)}
            row.update((f, getattr(m, f)) for f in fields)
        return take

    def _command(self, m: ChokeCommand) -> None:
        self.commands[m.step] = (m.u_c, float(m.saturated), float(m.mode))

    def _state(self, m: ControllerState) -> None:
        self.states[m.step] = m

    def latest(self) -> tuple[dict[str, float], float, float]:
        """(newest row with truth and estimate, latest r, latest u_c) for progress lines."""
        if not self.rows:
            return {}, _NAN, _NAN
        complete = [k for k in sorted(self.rows)[-200:]
                    if "p_bit_est" in self.rows[k] and "p_bit" in self.rows[k]]
        row = self.rows[complete[-1] if complete else max(self.rows)]
        r = self.states[max(self.states)].r if self.states else _NAN
        u = self.commands[max(self.commands)][0] if self.commands else _NAN
        return row, r, u

    def columns(self) -> dict[str, np.ndarray]:
        """The collected samples as offline-style columns (NaN where a value is missing)."""
        cols: dict[str, list[float]] = {c: [] for c in COLUMNS}
        held = dict.fromkeys(_HELD, _NAN)
        for step in sorted(self.rows):
            if step in self.commands:
                held["u_c"], held["saturated"], held["mode"] = self.commands[step]
            s = self.states.get(step)
            if s is not None:
                held.update(r=s.r, p_bit_hat=s.p_bit_hat, omega_hat=s.omega_hat,
                            theta_hat=s.theta_hat, sigma_hat=s.sigma_hat, eta_hat=s.eta_hat)
            row = self.rows[step]
            for c in COLUMNS:
                cols[c].append(held[c] if c in held else row.get(c, _NAN))
        return {c: np.asarray(v, dtype=float) for c, v in cols.items()}
