"""Figure 2 (and the lock-step half of figure 5): the lock-step ROS rig without the monitor.

Plant, estimator and controller as three processes (plant ``time_mode=lockstep``,
``duration=100``, ``wait_for=estimator,controller``) on paper_integrated. Throughput is
measured from the plant's own log timestamps, from "all nodes matched: starting time" to
"duration 100 s reached", so process start-up and discovery are not counted. While it runs,
utime+stime of each process is polled from /proc every 0.2 s (CPU share over the running
window). Repeated ``--repeats`` times; medians are reported.

If the EventsExecutor throughput misses the target (or with ``--compare-executors``), the
same runs are repeated with all three nodes under rclpy's SingleThreadedExecutor
(benchmarks/st_node.py swaps the executor class without touching src/).
"""

from __future__ import annotations

from benchlib import (
    CpuPoller,
    check_alive,
    check_exit,
    emit,
    figure,
    issues_note,
    log,
    log_issues,
    median,
    next_domain,
    node_argv,
    parser,
    run_dir,
    run_window,
)

SCENARIO = "paper_integrated"
DURATION = 100.0
NODES = ("estimator", "controller", "plant")
TARGET_STEPS, TARGET_RTF = 2000.0, 20.0
RUN_TIMEOUT = 300.0


def one_run(tag: str, executor: str) -> dict:
    """One lock-step run; its steps/s, RTF, per-node CPU shares and log issues."""
    from mpd_rig.launcher import RigProcesses

    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "lockstep", "duration": DURATION}},
                       wait_for=("estimator", "controller"))
    with rig:
        for node in NODES:
            rig.start(node, node_argv(rig, node, executor))
        poller = CpuPoller(rig, NODES)
        check_exit(rig, "plant", poller.wait("plant", RUN_TIMEOUT))
        check_alive(rig, ("estimator", "controller"))
        wall = run_window(rig.log("plant"))
        rig.stop_all()
        issues = log_issues(rig)
    steps = int(round(DURATION / 0.01)) + 1  # samples 0..10000, each integrated once
    shares, cpu_wall = poller.shares()
    return {"wall": wall, "steps_per_s": steps / wall, "rtf": steps * 0.01 / wall,
            "cpu": shares, "cpu_wall": cpu_wall, "issues": issues, "steps": steps,
            "other": poller.other_load()}


def series(executor: str, repeats: int) -> list[dict]:
    runs = []
    for i in range(repeats):
        r = one_run(f"lockstep_{executor}_{i + 1}", executor)
        log(f"lock-step ({executor}) run {i + 1}/{repeats}: {r['wall']:.2f} s wall, "
            f"{r['steps_per_s']:.0f} steps/s, x{r['rtf']:.1f}, CPU "
            + ", ".join(f"{n} {100 * v:.0f}%" for n, v in r["cpu"].items())
            + f"; other load {r['other']:.2f} cores")
        runs.append(r)
    return runs


def measure(repeats: int = 3, compare: bool | None = None) -> dict:
    figs: dict = {}
    runs = series("events", repeats)
    steps = median([r["steps_per_s"] for r in runs])
    rtf = median([r["rtf"] for r in runs])
    issues = [i for r in runs for i in r["issues"]]
    met = steps >= TARGET_STEPS and rtf >= TARGET_RTF
    each = ", ".join(f"{r['steps_per_s']:.0f}" for r in runs)
    figure(figs, "lockstep.steps_per_s", steps, "steps/s",
           f"median of {repeats} ({each}); 100 Hz plant, 20 Hz control, EventsExecutor, no "
           f"monitor; target >= {TARGET_STEPS:g}: {'met' if met else 'TARGET MISSED'}; "
           f"other load on the machine {median([r['other'] for r in runs]):.2f} cores"
           + issues_note(issues))
    figure(figs, "lockstep.steps_per_s_best", max(r["steps_per_s"] for r in runs), "steps/s",
           "best of the runs above: a run can lose up to seconds at its start when the first "
           "command is slow to come back (see the report), which the median absorbs only "
           "partly")
    figure(figs, "lockstep.rtf", rtf, "x",
           f"sim s per wall s (100.01 s sim / wall from 'starting time' to 'duration ... "
           f"reached'); target >= {TARGET_RTF:g}x: {'met' if met else 'TARGET MISSED'}")
    figure(figs, "lockstep.wall_100s", median([r["wall"] for r in runs]), "s",
           "median wall time of the 100 s run (start-up and discovery excluded)")
    for node in NODES:
        vals = [r["cpu"][node] for r in runs]
        figure(figs, f"cpu.lockstep.{node}", 100 * median(vals), "% core",
               f"utime+stime / wall over the running window (~{runs[0]['cpu_wall']:.1f} s), "
               f"median of the {repeats} lock-step runs above "
               f"({', '.join(f'{100 * v:.0f}' for v in vals)})")
    total = sum(100 * median([r["cpu"][n] for r in runs]) for n in NODES)
    figure(figs, "cpu.lockstep.total", total, "% core",
           "sum of the three nodes (of 200 % on this 2-core machine)")

    if compare is None:
        compare = not met
    if compare:
        st = series("single", repeats)
        st_steps = median([r["steps_per_s"] for r in st])
        st_each = ", ".join(f"{r['steps_per_s']:.0f}" for r in st)
        figure(figs, "lockstep.single_threaded.steps_per_s", st_steps, "steps/s",
               f"same runs with SingleThreadedExecutor in all three nodes (st_node.py "
               f"wrapper, src/ untouched), median of {repeats} "
               f"({st_each}); "
               f"{st_steps / steps:.2f}x the EventsExecutor figure; other load "
               f"{median([r['other'] for r in st]):.2f} cores"
               + issues_note([i for r in st for i in r["issues"]]))
        for node in NODES:
            figure(figs, f"cpu.lockstep.single_threaded.{node}",
                   100 * median([r["cpu"][node] for r in st]), "% core",
                   "SingleThreadedExecutor runs, as cpu.lockstep.*")
    else:
        figure(figs, "lockstep.single_threaded.steps_per_s", None, "steps/s",
               "not measured: the EventsExecutor target was met (use --compare-executors)")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--compare-executors", action="store_true", default=None,
                   help="always also run with SingleThreadedExecutor")
    args = p.parse_args()
    emit(measure(args.repeats, args.compare_executors), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
