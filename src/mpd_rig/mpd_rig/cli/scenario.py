"""``mpd-scenario``: list, validate and inspect scenario files."""

from __future__ import annotations

import argparse
import sys

import yaml
from mpd_common.scenario import ScenarioError

from ..scenarios import get_scenario, scenario_names, scenario_path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-scenario", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="the shipped scenarios")
    for name, text in (("check", "validate a scenario (exit 2 with the reason if invalid)"),
                       ("show", "print a scenario as validated"),
                       ("path", "print the file of a scenario"),
                       ("duration", "print the duration of a scenario (s)")):
        sub.add_parser(name, help=text).add_argument("scenario", help="name or YAML file")
    args = parser.parse_args(argv)
    try:
        if args.command == "list":
            for name in scenario_names():
                print(name)
            return 0
        scenario = get_scenario(args.scenario)
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"mpd-scenario: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "path":
        print(scenario_path(args.scenario).resolve())
    elif args.command == "duration":
        print(f"{scenario.duration:g}")
    elif args.command == "show":
        print(yaml.safe_dump({
            "name": scenario.name, "description": scenario.description,
            "duration": scenario.duration, "initial": scenario.initial,
            "events": [e.__dict__ for e in scenario.events]}, sort_keys=False,
            allow_unicode=True), end="")
    else:
        print(f"{scenario.path}: ok ({len(scenario.events)} events, "
              f"{scenario.duration:g} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
