"""``mpd-sim``: run a scenario offline with the rig's cores; write timeseries.csv and a PNG
(on the distributed plant also profiles.npz and profiles.png: pressure and flow along the
well)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from mpd_common.scenario import ScenarioError

from ..analysis.paper_claims import check
from ..analysis.plotting import plot_profiles, plot_run
from ..offline.simulation import Rig
from ..scenarios import get_scenario, scenario_names
from ..timeseries import write_csv
from .overrides import add_arguments, command_line, listed
from .pipes import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-sim", description=__doc__)
    parser.add_argument("scenario", nargs="?", help="scenario name or YAML file")
    parser.add_argument("--list", action="store_true", help="list the shipped scenarios")
    parser.add_argument("--out", type=Path, help="output folder (default runs/sim_<name>)")
    add_arguments(parser)
    parser.add_argument("--duration", type=float, help="override the scenario duration (s)")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG")
    args = parser.parse_args(argv)
    if listed(args):
        return 0
    if args.list:
        for name in scenario_names():
            print(f"{name:28s} {get_scenario(name).description}")
        return 0
    if not args.scenario:
        parser.error("a scenario is required (see --list)")
    overrides = command_line(args)
    try:
        scenario = get_scenario(args.scenario)
        if args.duration is not None:
            if not args.duration > 0.0:
                raise ScenarioError(f"--duration must be positive, got {args.duration}")
            scenario = type(scenario)(**{**scenario.__dict__, "duration": args.duration})
        rig = Rig(scenario, overrides)
        print(rig.controller_resolution.report(brief=("config",)), flush=True)
        start = time.perf_counter()
        result = rig.run()
        wall = time.perf_counter() - start
    except (ScenarioError, KeyError, ValueError) as exc:
        print(f"mpd-sim: error: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / f"sim_{scenario.name}"
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "timeseries.csv", result.data)
    if not args.no_plot:
        plot_run(out / "figures.png", result.data, scenario.name,
                 [e.t for e in scenario.events])
    if result.profiles is not None:
        np.savez_compressed(out / "profiles.npz", **result.profiles)
        if not args.no_plot:
            plot_profiles(out / "profiles.png", result.profiles,
                          f"{scenario.name}: distributed plant")
        print(f"wrote {out / 'profiles.npz'}" + ("" if args.no_plot else
                                                  f" and {out / 'profiles.png'}"))
    for change in result.changes:
        print(change)
    p = result["p_bit"]
    print(f"{scenario.name}: {scenario.duration:g} s simulated in {wall:.3f} s wall "
          f"(x{scenario.duration / wall:.0f}); final p_bit {p[-1]:.3f} bar, "
          f"r {result['r'][-1]:.1f} bar")
    for claim in check(scenario.name, result.data):  # the paper's claims, for its scenarios
        print(claim)
    print(f"wrote {out / 'timeseries.csv'}" + ("" if args.no_plot else
                                                f" and {out / 'figures.png'}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
