"""``mpd-montecarlo``: a scenario over N random plants with L1 and with PI; table, JSON, PNG."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mpd_common.scenario import ScenarioError

from ..montecarlo import BOUNDS, format_table, plot, study
from ..scenarios import get_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-montecarlo", description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_integrated",
                        help=f"scenario with Monte Carlo bounds: {', '.join(sorted(BOUNDS))} "
                             "(default paper_integrated)")
    parser.add_argument("-n", "--runs", type=int, default=1000, help="random plants (1000)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the plant draws (1)")
    parser.add_argument("--out", type=Path, help="output folder (default runs/montecarlo_<name>)")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG")
    args = parser.parse_args(argv)
    try:
        scenario = get_scenario(args.scenario)
        start = time.perf_counter()
        result = study(scenario, args.runs, args.seed)
        wall = time.perf_counter() - start
    except (ScenarioError, KeyError, ValueError) as exc:
        print(f"mpd-montecarlo: error: {exc}", file=sys.stderr)
        return 2
    result["wall_seconds"] = wall
    out = args.out or Path("runs") / f"montecarlo_{scenario.name}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    if not args.no_plot:
        plot(out / "distributions.png", result)
    b = result["bounds"]
    print(f"{scenario.name}: {args.runs} plants x 2 controllers, {scenario.duration:g} s each, "
          f"in {wall:.1f} s wall; bounds: {b['source']}")
    print(format_table(result))
    print(f"wrote {out / 'results.json'}" + ("" if args.no_plot else
                                              f" and {out / 'distributions.png'}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
