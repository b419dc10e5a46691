"""``--set NODE.PARAM=VALUE``: parameter overrides on the command line of the offline tools
(``mpd-sim``, ``mpd-montecarlo``, ``mpd-margins``)."""

from __future__ import annotations

import argparse
from collections.abc import Iterable

from mpd_common import yamlio

NODES = ("plant", "estimator", "controller")
HELP = "override a parameter, e.g. controller.gamma_sigma=2.0 (repeatable)"


def parse_override(text: str) -> tuple[str, str, object]:
    """Parse NODE.PARAM=VALUE (VALUE as a YAML 1.2 scalar); the argparse ``type``."""
    key, sep, value = text.partition("=")
    node, dot, name = key.partition(".")
    if not sep or not dot or not node or not name:
        raise argparse.ArgumentTypeError(f"expected NODE.PARAM=VALUE, got {text!r}")
    if node not in NODES:
        raise argparse.ArgumentTypeError(f"unknown node {node!r} in {text!r}; expected one of "
                                         f"{', '.join(NODES)}")
    return node, name, yamlio.load(value)


def collect(items: Iterable[tuple[str, str, object]]) -> dict[str, dict[str, object]]:
    """Node -> {parameter: value} (a later value for the same parameter wins)."""
    overrides: dict[str, dict[str, object]] = {}
    for node, name, value in items:
        overrides.setdefault(node, {})[name] = value
    return overrides
