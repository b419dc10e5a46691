"""Declarative parameter specifications shared by the cores, the nodes and the scenario files.

A :class:`ParamSpec` says what a parameter is (type from its default, unit, range or choices,
read-only or not). The nodes turn specs into ROS parameter descriptors; the offline
simulation and the scenario loader validate with the same specs, so a value means and is
checked the same way on every path.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

Value = bool | int | float | str


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (its type is the parameter's type), meaning and limits."""

    name: str
    default: Value
    description: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    read_only: bool = False
    choices: tuple[str, ...] = ()

    @property
    def type(self) -> type:
        """Python type of the parameter (bool, int, float or str)."""
        return type(self.default)

    def describe(self) -> str:
        """Description with unit and limits, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f" [{self.unit}]"
        if self.choices:
            text += f" (one of: {', '.join(self.choices)})"
        return text

    def validate(self, value: object) -> Value:
        """Return ``value`` converted to the parameter's type, or raise ValueError with why."""
        kind = self.type
        if kind is bool:
            if not isinstance(value, bool):
                raise ValueError(f"{self.name} expects true or false, got {value!r}")
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ValueError(f"{self.name} expects a string, got {value!r}")
            if self.choices and value not in self.choices:
                raise ValueError(f"{self.name} must be one of {list(self.choices)}, "
                                 f"got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{self.name} expects a number, got {value!r}")
        if kind is int:
            if isinstance(value, float):
                if not value.is_integer():
                    raise ValueError(f"{self.name} expects an integer, got {value!r}")
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{self.name} must be finite, got {value}")
        if self.min is not None and value < self.min:
            raise ValueError(f"{self.name} = {value} is below its minimum {self.min}")
        if self.max is not None and value > self.max:
            raise ValueError(f"{self.name} = {value} is above its maximum {self.max}")
        return value


class ParamTable:
    """Current values of a set of specs; every change is validated against its spec."""

    def __init__(self, specs: Iterable[ParamSpec], overrides: Mapping[str, object] = (),
                 renamed: Mapping[str, str] = ()):
        self.specs = {s.name: s for s in specs}
        self.renamed = dict(renamed)  #: former parameter name -> what replaced it (refused)
        self.values: dict[str, Value] = {n: s.default for n, s in self.specs.items()}
        for name, value in dict(overrides).items():
            self.values[name] = self.spec(name).validate(value)

    def spec(self, name: str) -> ParamSpec:
        """The spec of ``name``; KeyError with the known names if there is none."""
        try:
            return self.specs[name]
        except KeyError:
            if name in self.renamed:
                raise KeyError(f"parameter {name!r} no longer exists: {self.renamed[name]}"
                               ) from None
            raise KeyError(f"unknown parameter {name!r}; known: {sorted(self.specs)}") from None

    def __getitem__(self, name: str) -> Value:
        return self.values[name]

    def validated(self, name: str, value: object, *, initial: bool = False) -> Value:
        """Validate a change of ``name`` to ``value`` (read-only ones only when ``initial``)."""
        spec = self.spec(name)
        if spec.read_only and not initial:
            raise ValueError(f"{name} is read-only at run time")
        return spec.validate(value)
