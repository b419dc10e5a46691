"""``mpd-plot``: the paper-style figure of a run (p_bit, q_bit, choke) as a PNG, events marked.

PATH is a CSV written by mpd-sim or mpd-monitor, a run folder with timeseries.csv, or a
rosbag2 bag folder (whose applied changes are the events). Default output: figures.png in the
run's folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..analysis.plotting import plot_run
from .runinput import RunInputError, add_event_arguments, event_times, load_run

#: the columns plot_run draws
PLOT_COLUMNS = ("t", "p_bit", "p_bit_est", "r", "q_bit", "q_bit_est", "u_c", "z_c")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-plot", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("path", type=Path, help="CSV, run folder or rosbag2 bag folder")
    parser.add_argument("--out", type=Path, metavar="PNG",
                        help="output PNG (default: figures.png in the run's folder)")
    parser.add_argument("--title", help="figure title (default: the input's name)")
    add_event_arguments(parser)
    args = parser.parse_args(argv)
    try:
        run = load_run(args.path)
        events = event_times(args, run)
        missing = [c for c in PLOT_COLUMNS if c not in run.data]
        if missing:
            raise RunInputError(f"{args.path}: missing column(s) {', '.join(missing)}")
        n = len(run.data["t"])
        if n < 1 or any(len(run.data[c]) != n for c in PLOT_COLUMNS):
            raise RunInputError(f"{args.path}: no samples, or columns of different lengths")
        if not np.all(np.diff(run.data["t"]) > 0.0):
            raise RunInputError(f"{args.path}: t does not increase strictly")
    except RunInputError as exc:
        print(f"mpd-plot: error: {exc}", file=sys.stderr)
        return 2
    t = run.data["t"]
    events = [te for te in events if t[0] <= te <= t[-1]]  # others would stretch the axis
    out = args.out or run.folder / "figures.png"
    title = args.title if args.title is not None else \
        (args.path.name if args.path.name != "timeseries.csv" else args.path.parent.name)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        plot_run(out, run.data, title, events)
    except (OSError, ValueError) as exc:
        print(f"mpd-plot: error: cannot write {out}: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({n} samples, {len(events)} events marked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
