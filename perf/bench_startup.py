"""Rig start-up: how long the processes take to discover each other, with and without the
rig's Fast DDS profile (config/fastdds.xml, participants announcing every 0.5 s).

Each run starts the rig as it is used (``RigProcesses.start_rig``'s order: estimator,
controller, monitor, recorder, then the plant; lock-step ``paper_integrated`` for 5 s of sim
time) and reads intervals off the logs: from the launch of the first process to the plant's
"all nodes matched: starting time", and from the plant's "plant ready" (its own start-up
done) to that line, the wait for discovery. A second kind of run starts the controller
``--late`` s after the others (a controller of your own that is slow to start, a restarted
node): the interval is then from the controller's "controller ready" to the plant's start,
how long the others take to discover a late joiner. ``--repeats`` runs of each, alternating
with and without the profile so both share the machine's conditions; medians.

A/B (``--baseline DIR``): every run is also made on the baseline's installed rig
(benchlib.run_on), with and without this checkout's profile; figures ``NAME.baseline``.
"""

from __future__ import annotations

import os
import statistics
import time

import benchlib
from benchlib import (
    ROOT,
    check_exit,
    figure,
    log,
    log_time,
    next_domain,
    parser,
    run_dir,
    serve_or_measure,
)

PROFILE = ROOT / "config" / "fastdds.xml"
VARIANTS = {"profile": str(PROFILE), "none": None}
RUN_TIMEOUT = 120.0  # s wall for a 5 s run, start-up included


def one_run(tag: str, profile: str | None, late: float = 0.0) -> dict[str, float]:
    """One start of the rig, the controller ``late`` s after the others; the intervals (s) of
    the module docstring."""
    from mpd_rig.processes.launcher import RigProcesses, executable

    rig = RigProcesses(run_dir(tag), next_domain(), scenario="paper_integrated",
                       wait_for=("estimator", "controller", "monitor", "recorder"),
                       params={"plant": {"time_mode": "lockstep", "duration": 5.0}})
    rig.env.pop("FASTDDS_DEFAULT_PROFILES_FILE", None)
    if profile is not None:
        rig.env["FASTDDS_DEFAULT_PROFILES_FILE"] = profile
    with rig:
        launched = time.time()
        plan = rig.run_plan("timeseries.csv", "bag").plan()
        for node, arguments in sorted(plan, key=lambda p: late > 0 and p[0].name == "controller"):
            if late > 0 and node.name == "controller":
                time.sleep(late)
            rig.start(node.name, [executable(node.executable), *arguments])
        check_exit(rig, "plant", rig.wait("plant", RUN_TIMEOUT))
        rig.stop_all()
    text = rig.log("plant")
    ready, started = log_time(text, "plant ready"), log_time(text, "starting time")
    joined = log_time(rig.log("controller"), "controller ready")
    if ready is None or started is None or joined is None:
        raise RuntimeError(f"plant or controller log lacks its ready or start line:\n"
                           f"{text[-2000:]}")
    return {"launch": started - launched, "discovery": started - ready,
            "late_joiner": started - joined}


def measure(repeats: int, late: float, baseline=None) -> dict:
    runs: dict[tuple, list[dict[str, float]]] = {}
    for i in range(repeats):
        for joiner in (False, True):
            for variant, profile in VARIANTS.items():
                for side in benchlib.sides(baseline):
                    tag = f"startup_{variant}{'_late' if joiner else ''}_{i + 1}{side.suffix}"
                    r = benchlib.run_on(side, one_run, tag=tag, profile=profile,
                                        late=late if joiner else 0.0)
                    log(f"start-up ({side.label}, {variant}"
                        f"{f', controller {late:g} s late' if joiner else ''}) run {i + 1}/"
                        f"{repeats}: launch to start {r['launch']:.2f} s, plant ready to start "
                        f"{r['discovery']:.2f} s, controller ready to start "
                        f"{r['late_joiner']:.2f} s")
                    runs.setdefault((variant, joiner, side.suffix), []).append(r)
    figs: dict = {}
    for (variant, joiner, suffix), rs in runs.items():
        what = ("with config/fastdds.xml (scripts/env.sh's default)" if variant == "profile"
                else "without a Fast DDS profile (Fast DDS's defaults: announcements every 3 s)")
        keys = ((("late_joiner", f"the controller, started {late:g} s after the others: its "
                                 "'controller ready'"),) if joiner else
                (("launch", "first process launched"), ("discovery", "plant ready")))
        for key, text in keys:
            values = [r[key] for r in rs]
            figure(figs, f"startup.{variant}.{key}{suffix}", statistics.median(values), "s",
                   f"{text} -> plant's 'starting time', 5 processes, {what}; median of "
                   f"{len(values)}: {', '.join(f'{v:.2f}' for v in values)}")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0], baseline=True)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--late", type=float, default=2.0, help="s the late controller waits")
    args = p.parse_args()
    return serve_or_measure(args, globals(),
                            lambda: measure(args.repeats, args.late, args.baseline))


if __name__ == "__main__":
    os.chdir(ROOT)
    raise SystemExit(main())
