"""Figure 5 (free-running half): CPU of each rig process at time_scale 1.

The rig as it is used (``RigProcesses.start_rig``): plant (``time_mode=free``,
``time_scale=1``, ``duration=20`` s), estimator, controller, the monitor (``--csv``) and the
recorder (a bag). utime+stime of each process is read from /proc/<pid>/stat every 0.2 s; the
share of one core is the CPU-time increase over the wall time of the running window (from
the first poll after the plant logged "starting time" to the last poll with all of them
alive), so start-up imports and discovery are not counted. ``--repeats`` runs (default 2),
medians. Target: at most 3 % of a core for each of plant, estimator and controller; the
observers are reported separately. The lock-step half of figure 5 comes from the lock-step
runs (bench_lockstep.py).

A/B (``--baseline DIR``): each run is also made on the baseline's rig (this script's
``one_run`` under DIR's python, benchlib.run_on), alternating this, baseline; figures
``NAME.baseline``.
"""

from __future__ import annotations

import signal
from pathlib import Path

from benchlib import (
    CpuPoller,
    check_alive,
    check_exit,
    figure,
    issues_note,
    log,
    log_issues,
    median,
    next_domain,
    parser,
    run_dir,
    run_on,
    serve_or_measure,
    sides,
    wait_or_dump,
)

SCENARIO = "paper_integrated"
NODES = ("estimator", "controller", "plant")
OBSERVERS = ("monitor", "recorder")
TARGET = 3.0  # % of a core, each node


def one_run(tag: str, duration: float) -> dict:
    """One free-running x1 run with observers: each process's share of a core."""
    from mpd_rig.launcher import RigProcesses

    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "free", "time_scale": 1.0,
                                         "duration": duration}},
                       wait_for=("estimator", "controller", *OBSERVERS))
    with rig:
        rig.start_rig(bag="bag")
        poller = CpuPoller(rig, (*NODES, *OBSERVERS))
        check_exit(rig, "plant", poller.wait("plant", 3 * duration + 120.0))
        check_alive(rig, ("estimator", "controller", "recorder"))
        code = wait_or_dump(rig, "monitor", 30.0)
        if code is None:
            raise RuntimeError("monitor still running 30 s after the plant's end; log tail:\n"
                               + rig.log("monitor")[-2000:])
        check_exit(rig, "monitor", code)
        check_exit(rig, "recorder", rig.stop("recorder", signal.SIGTERM))
        rig.stop_all()
        issues = log_issues(rig)
    shares, wall = poller.shares()
    return {"cpu": shares, "wall": wall, "other": poller.other_load(), "issues": issues}


def figures(runs: list[dict], sfx: str) -> dict:
    """The figures of one side's runs (names suffixed ``sfx``)."""
    figs: dict = {}
    n = len(runs)

    def share(name: str) -> tuple[float, str]:
        vals = [100 * r["cpu"][name] for r in runs]
        return median(vals), ", ".join(f"{v:.1f}" for v in vals)

    issues = issues_note([i for r in runs for i in r["issues"]])
    for node in NODES:
        value, each = share(node)
        figure(figs, f"cpu.free_x1.{node}{sfx}", value, "% core",
               f"utime+stime / wall over ~{runs[0]['wall']:.0f} s of a free-running x1 run "
               f"with monitor and recorder (100 Hz samples, 20 Hz frames and commands); "
               f"median of {n}: {each}; target <= {TARGET:g}: "
               + ("met" if value <= TARGET else "TARGET MISSED")
               + (issues if node == "plant" else ""))
    total = sum(share(node)[0] for node in NODES)
    figure(figs, f"cpu.free_x1.total{sfx}", total, "% core",
           f"sum of the three nodes (of 200 % on this 2-core machine); other load on the "
           f"machine meanwhile {median([r['other'] for r in runs]):.2f} cores")
    for obs in OBSERVERS:
        value, each = share(obs)
        figure(figs, f"cpu.free_x1.observer.{obs}{sfx}", value, "% core",
               f"the {obs} in the same runs; median of {n}: {each}")
    return figs


def measure(duration: float = 20.0, repeats: int = 2, baseline: Path | None = None) -> dict:
    runs: dict = {side: [] for side in sides(baseline)}
    for i in range(repeats):
        for side, done in runs.items():
            log(f"cpu ({side.label}): free-running x1 for {duration:g} s, run {i + 1}/"
                f"{repeats} ...")
            done.append(run_on(side, one_run, tag=f"cpu_free_x1_{i + 1}{side.suffix}",
                               duration=duration))
    figs: dict = {}
    for side, done in runs.items():
        figs.update(figures(done, side.suffix))
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0], baseline=True)
    p.add_argument("--duration", type=float, default=20.0, help="sim s of each run")
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    return serve_or_measure(args, globals(),
                            lambda: measure(args.duration, args.repeats, args.baseline))


if __name__ == "__main__":
    raise SystemExit(main())
