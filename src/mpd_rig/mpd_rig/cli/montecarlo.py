"""``mpd-montecarlo``: a scenario over N random plants with L1 and with PI; table, JSON, PNG.

Runs in process, on a local Dask cluster (--workers N) or on the workers of a Dask scheduler
(--scheduler ADDRESS), with the same results for a seed. Each chunk of plants is stored in
OUT/chunks as it finishes: the same command resumes a study that was stopped. ``--set``
changes a parameter of every run (both controllers' runs: e.g. an L1 design) as part of the
scenario's initial values, so a study resumes only with the same settings; so do the delay
error range (--tau0-error), the run length (--duration) and the oscillation bound.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TextIO

from mpd_common.scenario import Scenario, ScenarioError

from ..montecarlo.store import StoreError
from ..montecarlo.study import (
    BOUNDS,
    CHUNK,
    DURATION,
    TAU_0_ERROR,
    Oscillation,
    Settings,
    format_table,
    plot,
    summary,
)
from ..montecarlo.workers import Study, WorkersError, open_workers
from ..offline.simulation import Rig
from ..provenance import provenance
from ..scenarios import DEFAULT_SCENARIO, get_scenario
from .overrides import add_arguments, command_line, listed
from .pipes import pipe_safe


def _duration(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


class ProgressBar:
    """Plants done, elapsed and remaining time on a stream: redrawn in place on a terminal,
    a line per tenth of the study otherwise."""

    WIDTH = 30

    def __init__(self, stream: TextIO = sys.stderr) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.start: float | None = None
        self.first = 0  #: plants done when the bar started (resumed)
        self.tenths = -1  #: last tenth written (not on a terminal)
        self.open = False  #: a line redrawn in place is not finished yet

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if self.start is None:
            self.start, self.first = now, done
        filled = self.WIDTH * done // total
        line = (f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {done}/{total} plants, "
                f"{_duration(now - self.start)}")
        if self.first < done < total:
            left = (now - self.start) / (done - self.first) * (total - done)
            line += f", about {_duration(left)} left"
        if self.tty:
            self.stream.write("\r" + line.ljust(80) + ("\n" if done == total else ""))
            self.open = done < total
        elif 10 * done // total > self.tenths:
            self.tenths = 10 * done // total
            self.stream.write(line + "\n")
        self.stream.flush()

    def end_line(self) -> None:
        """End a line left open on a terminal (before an error message)."""
        if self.open:
            self.stream.write("\n")
            self.open = False


def with_settings(scenario: Scenario, overrides: Mapping[str, Mapping[str, object]]
                  ) -> Scenario:
    """The scenario with ``overrides`` added to its initial values (checked: a bad name or
    value raises ValueError or KeyError here, not in a worker)."""
    if not overrides:
        return scenario
    initial = {node: dict(values) for node, values in scenario.initial.items()}
    for node, values in overrides.items():
        initial.setdefault(node, {}).update(values)
    changed = dataclasses.replace(scenario, initial=initial)
    Rig(changed)  # every runtime validates its parameters on construction
    return changed


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-montecarlo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                        help=f"scenario with Monte Carlo bounds: {', '.join(sorted(BOUNDS))} "
                             f"(default {DEFAULT_SCENARIO})")
    parser.add_argument("-n", "--runs", type=int, default=1000, help="random plants (1000)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the plant draws (1)")
    parser.add_argument("--chunk", type=int, default=CHUNK, metavar="PLANTS",
                        help=f"plants per chunk, one batch per controller ({CHUNK}); smaller "
                             "chunks spread a study over more workers. Part of the study: the "
                             "plants a seed draws depend on it")
    parser.add_argument("--tau0-error", type=float, nargs=2, default=TAU_0_ERROR,
                        metavar=("LOW", "HIGH"),
                        help="the L1 predictor's delay is τ_0 = τ (1 + e), e ~ U(LOW, HIGH) "
                             f"per plant (default {TAU_0_ERROR[0]:g} {TAU_0_ERROR[1]:g}; LOW = "
                             "HIGH fixes e: -0.1 -0.1 is τ_0 = 0.9 τ, -1 -1 is τ_0 = 0)")
    parser.add_argument("--duration", type=float, default=DURATION, metavar="SECONDS",
                        help=f"length of every run ({DURATION:g} s)")
    parser.add_argument("--oscillation-window", type=float, default=Oscillation.window,
                        metavar="SECONDS",
                        help="a pass needs p_bit's peak-to-peak below "
                             f"{Oscillation.p_bit:g} bar and the command's below "
                             f"{Oscillation.u_c:g} over the runs' last SECONDS "
                             f"({Oscillation.window:g})")
    parser.add_argument("--out", type=Path, help="output folder (default runs/montecarlo_<name>)")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG")
    parser.add_argument("--summary", type=Path, metavar="FILE",
                        help="also write the study without its per-plant arrays (the summary, "
                             "win rates, worst plants, settings, provenance) to FILE")
    add_arguments(parser)
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="run on an embedded Dask LocalCluster of N worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the workers of this Dask scheduler (tcp://HOST:8786, "
                            "tls://HOST:8786 with the TLS settings of the Dask config)")
    args = parser.parse_args(argv)
    if listed(args):
        return 0
    bar = ProgressBar()
    out = args.out
    try:
        overrides = command_line(args)
        scenario = get_scenario(args.scenario)
        print(Rig(scenario, overrides).controller_resolution.report(brief=("config",)),
              flush=True)
        scenario = with_settings(scenario, overrides)
        out = out or Path("runs") / f"montecarlo_{scenario.name}"
        settings = Settings(tuple(args.tau0_error), args.duration,
                            Oscillation(window=args.oscillation_window))
        study = Study(scenario, args.runs, args.seed, out / "chunks", args.chunk, settings)
        start = time.perf_counter()
        with open_workers(args.workers, args.scheduler) as workers:
            result = study.run(workers, bar)
        wall = time.perf_counter() - start
    except (ScenarioError, KeyError, ValueError, StoreError, WorkersError) as exc:
        bar.end_line()
        print(f"mpd-montecarlo: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        bar.end_line()
        print("mpd-montecarlo: interrupted" + (f"; the finished chunks are in {out / 'chunks'}: "
              "the same command resumes the study" if out else ""), file=sys.stderr)
        return 130
    chunks = len(study.sizes)
    command = shlex.join(["mpd-montecarlo", *(sys.argv[1:] if argv is None else argv)])
    result |= {"wall_seconds": wall, "where": workers.description,
               "resumed_chunks": study.resumed, "settings": overrides,
               "provenance": {**provenance(), "command": command}}
    (out / "results.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    if args.summary:
        args.summary.parent.mkdir(parents=True, exist_ok=True)
        args.summary.write_text(json.dumps(summary(result), indent=1) + "\n", encoding="utf-8")
    if not args.no_plot:
        plot(out / "distributions.png", result)
    b = result["bounds"]
    resumed = (f"; {study.resumed} of {chunks} chunks resumed from {out / 'chunks'}"
               if study.resumed else "")
    print(f"{scenario.name}: {args.runs} plants x 2 controllers, {study.scenario.duration:g} s "
          f"each, in {wall:.1f} s wall {workers.description} ({chunks} chunk"
          f"{'s' if chunks > 1 else ''}{resumed}); bounds: {b['source']}")
    print(settings.describe())
    if overrides:
        print("settings: " + ", ".join(f"{node}.{name}={value}" for node, values in
                                       overrides.items() for name, value in values.items()))
    print(format_table(result))
    print(f"wrote {out / 'results.json'}" + ("" if args.no_plot else
                                              f" and {out / 'distributions.png'}")
          + (f", the summary {args.summary}" if args.summary else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
