"""Assembling the rig's message streams, by plant step, into offline-style time series columns.

Used by the live monitor and by the bag reader (:func:`read_run`), so a ROS run (live or
recorded) and an offline ``mpd-sim`` run have the same columns
(:data:`mpd_rig.timeseries.COLUMNS`). Command and controller-state values are held between
control instants, as the offline run holds them.
It takes the frames the rig publishes (TopsideFrame, BottomholeTruthFrame,
BottomholeEstimateFrame: every sample of a control period) and the per-sample messages of
bags recorded before the frames (TopsideMeasurement, ...).

Two ways to take the rows out: :meth:`RunAssembler.columns` (the bag reader) gives every row
at once; streaming (the live monitor) takes the rows that can no longer change with
:meth:`RunAssembler.pop_final` as the run goes, and the rest with
:meth:`RunAssembler.pop_all` at the end, so memory stays bounded however long the run. Both
give the same rows and values, unless a message comes for a row that was already popped: its
values are then counted in ``late`` instead.

What cannot be a sample of the run is refused and counted in ``refused`` (the reason of the
last one in ``last_refusal``), as the rig's nodes refuse it: a frame whose arrays do not agree
or that spans more than a plant frame (:func:`mpd_common.validation.frame_problem`), and a
sample, command or state more than ``bound`` steps ahead of the newest top-side step (one
such message would otherwise make every row "old" at once and end the time series in gaps).
"""

from __future__ import annotations

import math
import warnings
from itertools import islice
from pathlib import Path

import numpy as np
from mpd_common.ros.time import from_time_msg
from mpd_common.validation import frame_problem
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

from ..bags.bagio import read_messages
from ..bags.migrate import decode
from ..timeseries import COLUMNS

_NAN = math.nan
#: the columns each sample stream fills (message field names = column names)
_TOPSIDE = ("q_pump", "p_choke", "p_pump", "q_choke", "q_back", "z_c")
_TRUTH = ("p_bit", "q_bit")
_ESTIMATE = ("p_bit_est", "q_bit_est", "zeta_est", "p_bit_correction")
_STREAMS = (_TOPSIDE, _TRUTH, _ESTIMATE)
#: the columns held from one control instant to the next (command, controller state)
_HELD = ("r", "u_c", "p_bit_hat", "omega_hat", "theta_hat", "sigma_hat", "eta_hat",
         "saturated", "mode")

Columns = dict[str, np.ndarray]


class RunAssembler:
    """Collects samples by step; :meth:`columns` returns them as arrays, or
    :meth:`pop_final` and :meth:`pop_all` stream them (see the module docstring)."""

    def __init__(self, bound: int = 12_000, keep: int = 200,
                 controller_state: bool = True) -> None:
        """``bound`` [samples]: :meth:`pop_final` returns a row at the latest once it is more
        than this many steps behind the newest step seen, complete or not (lost messages must
        not make memory grow); ``keep`` [rows]: popped rows kept for :meth:`latest`;
        ``controller_state`` False: the controller publishes no state (one of your own), so
        rows are final on commands alone."""
        self.rows: dict[int, dict[str, float]] = {}
        self.commands: dict[int, dict[str, float]] = {}
        self.states: dict[int, dict[str, float]] = {}
        self.received = 0
        self.late = 0  #: samples, commands and states that came for rows already popped
        self.refused = 0  #: frames, samples, commands and states that cannot be of the run
        self.last_refusal = ""  #: why the last of them was refused
        self.bound = bound
        self.keep = keep
        self._newest = dict.fromkeys(_STREAMS, -1)  # the newest step of each sample stream
        self._newest_step = -1  # of every stream
        # the newest step of each kind of controller output that rows wait for
        self._answered = {ChokeCommand: -1} | ({ControllerState: -1} if controller_state else {})
        self._latest_u = self._latest_r = _NAN  # u_c, r of the newest command, state
        self._done = -1  # the newest step popped
        self._held = dict.fromkeys(_HELD, _NAN)  # as of the newest row popped
        self._recent: dict[int, dict[str, float]] = {}  # the newest `keep` rows popped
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

    def _refuse(self, reason: str) -> None:
        self.refused += 1
        self.last_refusal = reason

    def _ahead(self, what: str, step: int) -> bool:
        """Refuse (and return True) a message of ``step`` more than ``bound`` steps ahead of
        the newest top-side step (none before the first top-side sample: an observer may join
        a running rig)."""
        top = self._newest[_TOPSIDE]
        if top < 0 or step <= top + self.bound:
            return False
        self._refuse(f"{what} for step {step}: more than {self.bound} steps ahead of the "
                     f"newest top-side step {top}")
        return True

    def _put(self, stream: tuple[str, ...], step: int, t: float, values) -> None:
        """One sample's values (of ``stream``'s fields) into the row of its step."""
        if self._ahead(f"a {stream[0]} sample", step):
            return
        self._newest[stream] = max(self._newest[stream], step)
        self._newest_step = max(self._newest_step, step)
        if step <= self._done:
            self.late += 1
            return
        row = self.rows.get(step)
        if row is None:
            row = self.rows[step] = {"t": t}
        row.update(zip(stream, values, strict=True))

    def _frame(self, stream: tuple[str, ...]):
        """A handler taking a frame's samples into their rows."""
        def take(m) -> None:
            problem = frame_problem(m, ("t", *stream))
            if problem:
                self._refuse(f"a {type(m).__name__}: {problem}")
                return
            columns = [getattr(m, f) for f in stream]
            for step, t, *values in zip(m.step, m.t, *columns, strict=True):
                self._put(stream, step, t, values)
        return take

    def _sample(self, stream: tuple[str, ...]):
        """A handler taking one per-sample message (bags recorded before the frames)."""
        def take(m) -> None:
            self._put(stream, m.step, from_time_msg(m.header.stamp),
                      [getattr(m, f) for f in stream])
        return take

    def _control(self, kind: type, store: dict, step: int, values: dict[str, float]) -> bool:
        """A command's or state's values into ``store``; True if it is the newest of its kind."""
        if self._ahead(f"a {kind.__name__}", step):
            return False
        self._newest_step = max(self._newest_step, step)
        if step <= self._done:
            self.late += 1
        else:
            store[step] = values
        newest = step >= self._answered.get(kind, -1)
        if newest and kind in self._answered:
            self._answered[kind] = step
        return newest

    def _command(self, m: ChokeCommand) -> None:
        values = {"u_c": m.u_c, "saturated": float(m.saturated), "mode": float(m.mode)}
        if self._control(ChokeCommand, self.commands, m.step, values):
            self._latest_u = m.u_c

    def _state(self, m: ControllerState) -> None:
        values = {"r": m.r, "p_bit_hat": m.p_bit_hat, "omega_hat": m.omega_hat,
                  "theta_hat": m.theta_hat, "sigma_hat": m.sigma_hat, "eta_hat": m.eta_hat}
        if self._control(ControllerState, self.states, m.step, values):
            self._latest_r = m.r

    def latest(self) -> tuple[dict[str, float], float, float]:
        """(newest row with truth and estimate, latest r, latest u_c) for progress lines;
        the row is taken from the newest ``keep`` rows, popped or not ({} if none)."""
        pending = [self.rows[k] for k in sorted(self.rows)[-self.keep:]]
        newest = [*self._recent.values(), *pending][-self.keep:]
        if not newest:
            return {}, self._latest_r, self._latest_u
        complete = [row for row in newest if "p_bit_est" in row and "p_bit" in row]
        return (complete or newest)[-1], self._latest_r, self._latest_u

    def columns(self) -> Columns:
        """The collected samples as offline-style columns (NaN where a value is missing);
        RuntimeError once rows have been popped (they are no longer here)."""
        if self._done >= 0:
            raise RuntimeError("columns() of a streamed run: rows were already popped")
        return self._columns(sorted(self.rows), dict.fromkeys(_HELD, _NAN))

    def pop_final(self) -> Columns:
        """The rows that can no longer change, in step order, as columns; forgotten here.

        Row k is final once a command and a controller state of a later step (> k) have come
        and each sample stream has given either its values of k or a later sample (each stream
        comes in step order, a command after the estimate it answers; a later step, not k
        itself, because a controller in a hold repeats the step it last answered); or once k is
        more than ``bound`` steps behind the newest step seen.
        """
        answered = min(self._answered.values())
        due = self._newest_step - self.bound  # rows before this are popped anyway
        steps = []
        for step in sorted(self.rows):
            if step >= due and not (step < answered and self._complete(step)):
                break
            steps.append(step)
        return self._pop(steps)

    def pop_all(self) -> Columns:
        """Every row still here (the end of a run), as :meth:`pop_final` gives them."""
        return self._pop(sorted(self.rows))

    def _complete(self, step: int) -> bool:
        """True if no sample stream can still bring a value for this row."""
        row = self.rows[step]
        return all(s[0] in row or self._newest[s] > step for s in _STREAMS)

    def _pop(self, steps: list[int]) -> Columns:
        """The rows of ``steps`` (ascending, all after the rows popped before) as columns,
        moved to the recent rows; commands and states up to the last of them forgotten."""
        cols = self._columns(steps, self._held)
        if not steps:
            return cols
        done = self._done = steps[-1]
        for step in steps:
            self._recent[step] = self.rows.pop(step)
        for step in list(islice(self._recent, max(0, len(self._recent) - self.keep))):
            del self._recent[step]
        self.commands = {k: v for k, v in self.commands.items() if k > done}
        self.states = {k: v for k, v in self.states.items() if k > done}
        return cols

    def _columns(self, steps: list[int], held: dict[str, float]) -> Columns:
        """The rows of ``steps`` as columns; ``held`` (command and state values held from the
        rows before) is updated at each control instant."""
        cols: dict[str, list[float]] = {c: [] for c in COLUMNS}
        for step in steps:
            command = self.commands.get(step)
            if command is not None:
                held.update(command)
            state = self.states.get(step)
            if state is not None:
                held.update(state)
            row = self.rows[step]
            for c in COLUMNS:
                cols[c].append(held[c] if c in held else row.get(c, _NAN))
        return {c: np.asarray(v, dtype=float) for c, v in cols.items()}


def read_run(bag: str | Path) -> tuple[dict, list[float]]:
    """A recorded rig run as offline-style columns, and the sim times of applied changes.

    Messages recorded under an older definition of their type are read with the bag's own
    definition (:mod:`mpd_rig.bags.migrate`)."""
    run = RunAssembler()
    event_times: list[float] = []
    wanted = ("TopsideFrame", "BottomholeTruthFrame", "BottomholeEstimateFrame",
              "TopsideMeasurement", "BottomholeTruth", "BottomholeEstimate", "ChokeCommand",
              "ControllerState", "AppliedChange")
    for m in read_messages(bag):
        if not m.type_name.startswith("mpd_interfaces/") or \
                m.type_name.rsplit("/", 1)[-1] not in wanted:
            continue
        msg = decode(m.type_name, m.schema, m.data)
        if m.type_name.endswith("/AppliedChange"):
            if msg.accepted:
                event_times.append(m.log_time_ns * 1e-9)
        else:
            run.add(msg)
    if not run.rows:
        raise ValueError(f"{bag}: no rig samples (mpd/topside, mpd/truth, ...) in the bag")
    if run.refused:
        warnings.warn(f"{bag}: {run.refused} messages refused, not in the time series (the "
                      f"last: {run.last_refusal})", stacklevel=2)
    return run.columns(), sorted(set(event_times))
