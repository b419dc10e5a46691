"""The inputs of ``mpd-kpi`` and ``mpd-plot``: a run's CSV, run folder or rosbag2 bag folder."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..timeseries import read_csv


class RunInputError(Exception):
    """The path is not a readable run (the message says why)."""


@dataclass
class RunInput:
    """A run's columns, its event times (s) and where it came from."""

    path: Path  #: the path given
    kind: str  #: "csv" or "bag"
    data: dict[str, np.ndarray]  #: columns as mpd-sim writes them (bar, m³/s, s)
    event_times: list[float]  #: sim times of applied changes (bags), or given ones (s)
    folder: Path  #: default output folder: the run folder, the CSV's, or the bag's parent


def _is_bag(path: Path) -> bool:
    if path.is_file():
        return path.suffix in (".mcap", ".db3")
    return (path / "metadata.yaml").is_file() or any(path.glob("*.mcap")) or \
        any(path.glob("*.db3"))


def load_run(path: str | Path) -> RunInput:
    """Read a CSV written by mpd-sim / mpd-monitor, a run folder with timeseries.csv, or a
    rosbag2 bag folder (through mpd_rig.observers.assembly.read_run); raise RunInputError if it
    is none."""
    path = Path(path)
    if not path.exists():
        raise RunInputError(f"{path}: no such file or folder")
    folder = path if path.is_dir() else path.parent
    if path.is_dir() and (path / "timeseries.csv").is_file():
        csv = path / "timeseries.csv"
    elif _is_bag(path):
        # outputs go beside the bag, not into it: a bag folder holds the bag only
        return _load_bag(path, path.parent if path.is_dir() else folder)
    elif path.is_file():
        csv = path
    else:
        raise RunInputError(
            f"{path}: neither a CSV file, a run folder with timeseries.csv, nor a rosbag2 bag "
            "folder (metadata.yaml or *.mcap)")
    try:
        data = read_csv(csv)
    except (OSError, ValueError) as exc:  # UnicodeDecodeError is a ValueError
        raise RunInputError(f"{csv}: not a run time-series CSV: {exc}") from None
    return RunInput(path, "csv", data, [], folder)


def _load_bag(path: Path, folder: Path) -> RunInput:
    try:
        from ..observers.assembly import read_run
    except ImportError as exc:
        raise RunInputError(f"{path}: looks like a rosbag2 bag, but reading bags needs "
                            "mpd_rig.observers.assembly.read_run, which is not available "
                            f"({exc})") \
            from None
    try:
        data, event_times = read_run(path)
    except Exception as exc:  # any failure of the reader means bad input here
        raise RunInputError(f"{path}: cannot read the bag: {type(exc).__name__}: {exc}") \
            from None
    return RunInput(path, "bag", {k: np.asarray(v, dtype=float) for k, v in data.items()},
                    [float(te) for te in event_times], folder)


def add_event_arguments(parser: argparse.ArgumentParser) -> None:
    """--event T (repeatable) and --scenario NAME|FILE: event times for CSV inputs."""
    parser.add_argument("--event", type=float, action="append", default=[], metavar="T",
                        help="an event time (s) to mark / split at; repeatable")
    parser.add_argument("--scenario", metavar="NAME|FILE",
                        help="take the event times of this scenario (a CSV has none)")


def event_times(args: argparse.Namespace, run: RunInput) -> list[float]:
    """The run's event times and those given on the command line, sorted and distinct."""
    times = [*run.event_times, *args.event]
    if args.scenario:
        from mpd_common.scenario import ScenarioError

        from ..scenarios import get_scenario

        try:
            times += [e.t for e in get_scenario(args.scenario).events]
        except (ScenarioError, OSError) as exc:
            raise RunInputError(f"--scenario: {exc}") from None
    return sorted(set(times))
