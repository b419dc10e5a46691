"""``mpd-rig-plan``: the rig's processes of one run (:mod:`mpd_rig.processes.rig_plan`), one per
line."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from ..processes.rig_plan import MODES, RigRun
from .pipes import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """``mpd-rig-plan``: print the rig's processes, one per line: name, executable and
    arguments separated by tabs (what ``scripts/run_rig.sh`` starts)."""
    p = argparse.ArgumentParser(prog="mpd-rig-plan", description=main.__doc__)
    p.add_argument("--scenario-file", default="")
    p.add_argument("--mode", choices=MODES)
    p.add_argument("--scale", type=float)
    p.add_argument("--duration", type=float)
    p.add_argument("--namespace", default="")
    p.add_argument("--csv", help="the time series (the observer's CSV; default: none)")
    p.add_argument("--progress", action="store_true", help="the observer prints progress")
    p.add_argument("--bag", help="the recorder's bag folder: the recorder is the run's "
                   "observer (default: no recorder, the monitor)")
    p.add_argument("--max-bag-duration", help="passed to mpd-record")
    p.add_argument("--max-bag-size", help="passed to mpd-record")
    p.add_argument("--params-file", nargs=2, action="append", default=[],
                   metavar=("NODE", "FILE"))
    p.add_argument("--well-file", help="the well description (default: config's well.yaml)")
    p.add_argument("--controller", default="", help="command line of a controller node of "
                   "your own, started in place of ours")
    p.add_argument("--design", default="", help="named design of our controller "
                   "(default: the scenario's, else default)")
    p.add_argument("--live", default="", metavar="[HOST:]PORT", help="the monitor serves the "
                   "run to Foxglove on this address (mpd-monitor --live; default: no live view)")
    p.add_argument("--only", default="", help="comma-separated processes to print (the ones "
                   "of one host, docs/deployment.md, \"Across hosts\"; default: all)")
    p.add_argument("--shell", action="store_true", help="print each process as a shell "
                   "command line (executable and quoted arguments) instead of the table")
    args = p.parse_args(argv)
    try:
        run = RigRun(args.scenario_file, args.mode, args.scale, args.duration, args.namespace,
                     args.csv, not args.progress, args.bag,
                     [x for opt in ("max_bag_duration", "max_bag_size")
                      if getattr(args, opt) is not None
                      for x in (f"--{opt.replace('_', '-')}", getattr(args, opt))],
                     {node: str(Path(f).resolve()) for node, f in args.params_file},
                     well_file=str(Path(args.well_file).resolve()) if args.well_file else None,
                     controller_command=shlex.split(args.controller),
                     design=args.design, live=args.live)
    except ValueError as exc:
        print(f"mpd-rig-plan: error: {exc}", file=sys.stderr)
        return 2
    plan = run.plan()
    only = [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = set(only) - {node.name for node, _ in plan}
    if unknown:
        print(f"mpd-rig-plan: error: --only names processes not in this run: "
              f"{sorted(unknown)}; the run has {[node.name for node, _ in plan]}",
              file=sys.stderr)
        return 2
    for node, arguments in plan:
        if only and node.name not in only:
            continue
        if args.shell:
            print(shlex.join([node.executable, *arguments]))
        else:
            print("\t".join([node.name, node.executable, *arguments]))
    return 0
