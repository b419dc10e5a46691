"""``mpd-kpi``: benchmark-style KPIs of a run, per set-point segment and in total.

PATH is a CSV written by mpd-sim or mpd-monitor, a run folder with timeseries.csv, or a
rosbag2 bag folder. The run is split at every change of the set-point r and at the events (a
bag's applied changes, --event, --scenario). Prints a table and writes the KPIs as JSON
(default: kpi.json in the run's folder). Definitions: mpd_rig.analysis.kpi.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ..analysis.kpi import SKIP_GROUPS, RunKPI, SegmentKPI, compute_kpis
from .pipes import pipe_safe
from .runinput import RunInputError, add_event_arguments, event_times, load_run

#: table columns: header, unit, SegmentKPI attribute, width, decimals (None: text)
_TABLE = (
    ("seg", "", "index", 5, None), ("cause", "", "cause", 7, None),
    ("t_start", "s", "t_start", 8, 2), ("t_end", "s", "t_end", 8, 2),
    ("r", "bar", "r_target", 7, 2), ("step", "bar", "step", 7, 2),
    ("rise", "s", "rise_time", 6, 2), ("t90", "s", "time_to_90", 6, 2),
    ("settle", "s", "settling_time", 6, 2), ("over", "bar", "overshoot", 6, 3),
    ("ss_err", "bar", "steady_state_error", 7, 4), ("IAE", "bar.s", "iae", 8, 2),
    ("RMSE", "bar", "rmse", 6, 3), ("max_err", "bar", "max_error", 7, 3),
    ("p_est", "bar", "max_p_est_error", 6, 3), ("travel", "1", "u_c_travel", 6, 3),
    ("effort", "1/s", "u_c_effort", 6, 3), ("sat", "s", "time_saturated", 6, 2),
)


def _cell(value: object, width: int, decimals: int | None) -> str:
    if decimals is None:
        return str(value).ljust(width)
    if not math.isfinite(value):
        return "-".rjust(width)
    return f"{value:>{width}.{decimals}f}"


def _row(s: SegmentKPI) -> str:
    return " ".join(_cell(("total" if s.index < 0 else s.index) if a == "index"
                          else getattr(s, a), w, d) for _, _, a, w, d in _TABLE)


def _header() -> list[str]:
    def cell(text: str, w: int, d: int | None) -> str:
        return text.ljust(w) if d is None else text.rjust(w)

    return [" ".join(cell(h, w, d) for h, _, _, w, d in _TABLE),
            " ".join(cell(f"({u})" if u else "", w, d) for _, u, _, w, d in _TABLE)]


def format_table(kpis: RunKPI) -> str:
    """One row per segment and one for the whole run."""
    lines = _header()
    lines += [_row(s) for s in kpis.segments]
    lines.append(_row(kpis.total))
    return "\n".join(lines)


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-kpi", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("path", type=Path, help="CSV, run folder or rosbag2 bag folder")
    parser.add_argument("--json", type=Path, metavar="OUT",
                        help="JSON output (default: kpi.json in the run's folder)")
    parser.add_argument("--band-fraction", type=float, default=0.05, metavar="F",
                        help="settling band as a fraction of the step size (default 0.05)")
    parser.add_argument("--band-min", type=float, default=0.0, metavar="BAR",
                        help="smallest settling band in bar (default 0)")
    add_event_arguments(parser)
    args = parser.parse_args(argv)
    try:
        run = load_run(args.path)
        events = event_times(args, run)
        kpis = compute_kpis(run.data, events, band_fraction=args.band_fraction,
                            band_min=args.band_min)
    except (RunInputError, ValueError) as exc:
        print(f"mpd-kpi: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.path} ({run.kind}, {kpis.total.n_samples} samples, "
          f"{kpis.total.t_end - kpis.total.t_start:g} s, {len(kpis.segments)} segments); "
          f"settling band max({kpis.band_fraction:g}·|step|, {kpis.band_min:g} bar)")
    print(format_table(kpis))
    skipped = {g: kpis.total.skipped[g] for g in SKIP_GROUPS if kpis.total.skipped.get(g)}
    if skipped:
        print("NaN samples left out: " + ", ".join(f"{g} {n}" for g, n in skipped.items()))
    if kpis.missing_columns:
        print(f"columns not in the data (their KPIs are empty): "
              f"{', '.join(kpis.missing_columns)}")
    out = args.json or run.folder / "kpi.json"
    doc = {"input": str(args.path), "kind": run.kind, **kpis.to_dict()}
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        print(f"mpd-kpi: error: cannot write {out}: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
