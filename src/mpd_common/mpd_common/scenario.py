"""Scenario files: initial parameters per node and a timed list of parameter changes.

Format (YAML)::

    name: paper_pump_drop
    description: Fig. 11, pump drop from 1000 to 250 l/min at t = 40 s
    duration: 100.0                   # s
    initial:                          # per node: parameter: value (node parameters)
      plant: {q_pump: 0.016667}
      controller: {r: 340.0}
    events:                           # in non-decreasing time
      - {t: 40.0, node: plant, parameter: q_pump, value: 0.0041667, ramp_time: 0.0}
    excitation:                       # optional: a test signal added to the choke command
      {kind: multisine, amplitude: 0.005, f_min: 0.01, f_max: 1.0, start: 100.0}

The excitation (benchmark T6/T7, :class:`mpd_common.excitation.Excitation`) is applied by the
plant. Errors name the file, the line and the key, and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import yamlio
from .excitation import Excitation, ExcitationError
from .parameters import ParamSpec, Value

NODES = ("plant", "estimator", "controller")
_TOP_KEYS = {"name", "description", "duration", "initial", "events", "excitation"}
_EVENT_KEYS = {"t", "node", "parameter", "value", "ramp_time", "note"}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message says where and why."""


@dataclass(frozen=True)
class ScenarioEvent:
    """One timed change: at sim time t (s), set node.parameter to value (ramped over ramp_time)."""

    t: float
    node: str
    parameter: str
    value: Value
    ramp_time: float = 0.0
    note: str = ""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario."""

    name: str
    description: str
    duration: float
    initial: dict[str, dict[str, Value]] = field(default_factory=dict)
    events: tuple[ScenarioEvent, ...] = ()
    path: str = ""
    excitation: Excitation | None = None  #: test signal at the plant input (T6/T7)

    def events_for(self, node: str) -> list[ScenarioEvent]:
        """The events addressed to ``node``."""
        return [e for e in self.events if e.node == node]


def _plain(node: yaml.Node, lines: dict[tuple, int], path: tuple) -> object:
    """Convert a composed YAML node to Python, recording the line of every path."""
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            key = yamlio.load(yaml.serialize(key_node))
            if key in out:
                raise ScenarioError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
            out[key] = _plain(value_node, lines, (*path, key))
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_plain(v, lines, (*path, i)) for i, v in enumerate(node.value)]
    return yamlio.load(yaml.serialize(node))


def _where(source: str, lines: dict[tuple, int], path: tuple) -> str:
    line = lines.get(path)
    key = "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else str(p))
                  for i, p in enumerate(path)) or "<top>"
    return f"{source}:{line}: {key}" if line else f"{source}: {key}"


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def parse_scenario(text: str, source: str = "<scenario>",
                   specs: Mapping[str, Mapping[str, ParamSpec]] | None = None) -> Scenario:
    """Parse and validate scenario text; ``specs`` (node → name → spec) checks the values."""
    lines: dict[tuple, int] = {}
    try:
        root = yamlio.compose(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {exc}") from None
    if root is None:
        raise ScenarioError(f"{source}: empty scenario file")
    data = _plain(root, lines, ())

    def fail(path: tuple, why: str) -> ScenarioError:
        return ScenarioError(f"{_where(source, lines, path)}: {why}")

    if not isinstance(data, dict):
        raise fail((), "expected a mapping with keys name, duration, initial, events")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise fail((sorted(unknown, key=str)[0],),
                   f"unknown key; expected one of {sorted(_TOP_KEYS)}")
    for key in ("name", "duration"):
        if key not in data:
            raise fail((), f"missing required key {key!r}")
    name, description = data["name"], data.get("description", "")
    if not isinstance(name, str) or not name:
        raise fail(("name",), "expected a non-empty string")
    if not isinstance(description, str):
        raise fail(("description",), "expected a string")
    try:
        duration = _number(data["duration"], "duration")
    except ValueError as exc:
        raise fail(("duration",), str(exc)) from None
    if duration <= 0.0:
        raise fail(("duration",), f"must be positive, got {duration}")

    def check_value(path: tuple, node: str, parameter: str, value: object,
                    initial: bool) -> Value:
        if specs is None or node not in specs:
            if isinstance(value, dict | list) or value is None:
                raise fail(path, f"expected a scalar value, got {value!r}")
            return value
        spec = specs[node].get(parameter)
        if spec is None:
            raise fail(path, f"unknown parameter {parameter!r} of node {node!r}")
        if spec.read_only and not initial:
            raise fail(path, f"{parameter} is read-only and cannot change during a run")
        try:
            return spec.validate(value)
        except ValueError as exc:
            raise fail(path, str(exc)) from None

    initial_raw = data.get("initial") or {}
    if not isinstance(initial_raw, dict):
        raise fail(("initial",), "expected a mapping node -> {parameter: value}")
    errors: list[str] = []  # every problem of the initial values and the events, in order
    initial: dict[str, dict[str, Value]] = {}
    for node, params in initial_raw.items():
        if node not in NODES:
            errors.append(str(fail(("initial", node),
                                   f"unknown node; expected one of {list(NODES)}")))
            continue
        if not isinstance(params, dict):
            errors.append(str(fail(("initial", node), "expected a mapping parameter -> value")))
            continue
        initial[node] = {}
        for p, v in params.items():
            try:
                initial[node][p] = check_value(("initial", node, p), node, p, v, True)
            except ScenarioError as exc:
                errors.append(str(exc))

    events_raw = data.get("events") or []
    if not isinstance(events_raw, list):
        raise fail(("events",), "expected a list of events")
    events = []
    last_t = 0.0

    def event(i: int, ev: object) -> ScenarioEvent:
        path = ("events", i)
        if not isinstance(ev, dict):
            raise fail(path, "expected a mapping with t, node, parameter, value")
        unknown = set(ev) - _EVENT_KEYS
        if unknown:
            bad = sorted(unknown, key=str)[0]
            raise fail((*path, bad), f"unknown key; expected one of {sorted(_EVENT_KEYS)}")
        for key in ("t", "node", "parameter", "value"):
            if key not in ev:
                raise fail(path, f"missing required key {key!r}")
        try:
            t = _number(ev["t"], "t")
            ramp = _number(ev.get("ramp_time", 0.0), "ramp_time")
        except ValueError as exc:
            raise fail(path, str(exc)) from None
        if t < 0.0 or t > duration:
            raise fail((*path, "t"), f"event time {t} s is outside the run [0, {duration}]")
        if t < last_t:
            raise fail((*path, "t"), f"events out of order: t = {t} s after t = {last_t} s")
        if ramp < 0.0:
            raise fail((*path, "ramp_time"), "must be >= 0")
        node, parameter = ev["node"], ev["parameter"]
        if node not in NODES:
            raise fail((*path, "node"), f"unknown node {node!r}; expected one of {list(NODES)}")
        if not isinstance(parameter, str):
            raise fail((*path, "parameter"), "expected a parameter name")
        value = check_value((*path, "value"), node, parameter, ev["value"], False)
        return ScenarioEvent(t, node, parameter, value, ramp, str(ev.get("note", "")))

    for i, ev in enumerate(events_raw):
        try:
            events.append(event(i, ev))
        except ScenarioError as exc:
            errors.append(str(exc))
            continue
        last_t = events[-1].t
    excitation = None
    if "excitation" in data:
        try:
            excitation = _excitation(data["excitation"], duration)
        except ExcitationError as exc:
            path = ("excitation", exc.key) if exc.key else ("excitation",)
            where = _where(source, lines, path if path in lines else ("excitation",))
            key = "" if path in lines else f".{exc.key}"  # a key the file does not give
            errors.append(f"{where}{key}: {exc.why}")
    if errors:
        raise ScenarioError("\n".join(errors))
    return Scenario(name, description, duration, initial, tuple(events), source, excitation)


def _excitation(data: object, duration: float) -> Excitation:
    """The scenario's excitation, checked against the run's duration (s)."""
    if not isinstance(data, dict):
        raise ExcitationError("", "expected a mapping {kind: multisine | chirp, amplitude, "
                                  "f_min, f_max, ...}")
    excitation = Excitation.from_mapping(data)
    if excitation.start >= duration:
        raise ExcitationError("start", f"{excitation.start} s is not within the run "
                                       f"[0, {duration})")
    return excitation


def load_scenario(path: str | Path,
                  specs: Mapping[str, Mapping[str, ParamSpec]] | None = None) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror}") from None
    return parse_scenario(text, str(path), specs)


def node_section(path: str | Path, node: str, specs: Mapping[str, ParamSpec]
                 ) -> tuple[dict[str, Value], list[ScenarioEvent]]:
    """The initial parameters and the events of one node in a scenario file (validated)."""
    scenario = load_scenario(path, {node: specs})
    return dict(scenario.initial.get(node, {})), scenario.events_for(node)
