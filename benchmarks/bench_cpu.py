"""Figure 5 (free-running half): CPU of each node process at time_scale 1.

Plant (``time_mode=free``, ``time_scale=1``, ``duration=20``), estimator and controller, no
monitor. utime+stime of each process is read from /proc/<pid>/stat every 0.2 s; the share
of one core is the CPU-time increase over the wall time of the running window (from the
first poll after the plant logged "starting time" to the last poll with all three alive),
so start-up imports and discovery are not counted. The lock-step half of figure 5 comes from
the lock-step throughput runs (bench_lockstep.py).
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
    next_domain,
    parser,
    run_dir,
)

SCENARIO = "paper_integrated"
NODES = ("estimator", "controller", "plant")


def measure(duration: float = 20.0) -> dict:
    from mpd_rig.launcher import RigProcesses

    figs: dict = {}
    log(f"cpu: free-running x1 for {duration:g} s ...")
    rig = RigProcesses(run_dir("cpu_free_x1"), next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "free", "time_scale": 1.0,
                                         "duration": duration}},
                       wait_for=("estimator", "controller"))
    with rig:
        for node in NODES:
            rig.start_node(node)
        poller = CpuPoller(rig, NODES)
        check_exit(rig, "plant", poller.wait("plant", 3 * duration + 120.0))
        check_alive(rig, ("estimator", "controller"))
        rig.stop_all()
        issues = log_issues(rig)
    shares, wall = poller.shares()
    for node in NODES:
        figure(figs, f"cpu.free_x1.{node}", 100 * shares[node], "% core",
               f"utime+stime / wall over {wall:.1f} s of a free-running x1 run "
               f"(100 Hz samples, 20 Hz commands)" + (issues_note(issues) if node == "plant"
                                                      else ""))
    figure(figs, "cpu.free_x1.total", 100 * sum(shares.values()), "% core",
           f"sum of the three nodes (of 200 % on this 2-core machine); other load on the "
           f"machine meanwhile {poller.other_load():.2f} cores")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=20.0)
    args = p.parse_args()
    emit(measure(args.duration), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
