"""Stability margins of a scenario with an excitation (benchmark T6/T7): identified from a run
(offline, or a recorded ROS run's timeseries.csv) and from the linearised loop, each with its
verdict against the margin criteria (mpd_rig.analysis.margins.CRITERIA)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
from mpd_common.scenario import ScenarioError

from ..analysis.margins import CRITERIA, analytic_response, identify_run, margins
from ..offline.simulation import Rig
from ..scenarios import get_scenario
from ..timeseries import read_csv
from .overrides import add_arguments, command_line, listed
from .pipes import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-margins", description=__doc__)
    parser.add_argument("scenario", nargs="?",
                        help="scenario name or YAML file with an excitation")
    add_arguments(parser)
    parser.add_argument("--amplitude", type=float,
                        help="override the excitation's peak amplitude (opening)")
    parser.add_argument("--csv", type=Path,
                        help="identify from this recorded run instead of simulating")
    parser.add_argument("--points", type=int, default=2000,
                        help="frequencies of the dense analytic grid (default 2000)")
    args = parser.parse_args(argv)
    if listed(args):
        return 0
    if not args.scenario:
        parser.error("a scenario is required")
    overrides = command_line(args)
    try:
        scenario = get_scenario(args.scenario)
        excitation = scenario.excitation
        if excitation is None:
            raise ScenarioError(f"{scenario.path}: the scenario has no excitation")
        if args.amplitude is not None:
            excitation = dataclasses.replace(excitation, amplitude=args.amplitude)
            scenario = dataclasses.replace(scenario, excitation=excitation)
        rig = Rig(scenario, overrides)
        print(rig.controller_resolution.report(brief=("config",)), flush=True)
        run = read_csv(args.csv) if args.csv else rig.run()
        identified = identify_run(run, excitation)
        on_lines = analytic_response(scenario, identified.f, overrides)
        dense = analytic_response(
            scenario, np.geomspace(excitation.f_min, excitation.f_max, args.points), overrides)
    except (ScenarioError, KeyError, ValueError, OSError) as exc:
        print(f"mpd-margins: error: {exc}", file=sys.stderr)
        return 2
    ratio = identified.L / on_lines.L
    print(f"{scenario.name}: {excitation.kind} of {excitation.amplitude:g} peak opening, "
          f"{excitation.f_min:g}-{excitation.f_max:g} Hz, {len(identified.f)} frequencies"
          + (f", from {args.csv}" if args.csv else ""))
    print(f"  criteria: {CRITERIA}")
    for label, response in (("identified", identified), ("analytic, same f", on_lines),
                            (f"analytic, {args.points} f", dense)):
        m = margins(response)
        print(f"  {label:18s} {m}\n  {'':18s} {CRITERIA.verdict(m)}")
    print(f"  identified/analytic: |L| within {np.max(np.abs(np.abs(ratio) - 1.0)):.2%}, "
          f"phase within {np.degrees(np.max(np.abs(np.angle(ratio)))):.2f} deg; "
          f"coherence >= {np.min(identified.coherence):.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
