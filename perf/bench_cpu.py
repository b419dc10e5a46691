"""Figure 5 (free-running half): CPU of each rig process at time_scale 1.

The rig as it is used (``RigProcesses.start_rig``): plant (``time_mode=free``,
``time_scale=1``, ``duration=20`` s), estimator, controller and the recorded run's observer
(the recorder, bag and CSV; on code from before the one observer, a baseline: the monitor and
the recorder). utime+stime of each process is read from /proc/<pid>/stat every 0.2 s; the
share of one core is the CPU-time increase over the wall time of the running window (from
the first poll after the plant logged "starting time" to the last poll with all of them
alive), so start-up imports and discovery are not counted. ``--repeats`` runs (default 2),
medians. Target: at most 3 % of a core for each of plant, estimator and controller; the
observers are reported separately. The lock-step half of figure 5 comes from the lock-step
runs (bench_lockstep.py).

The floor (``cpu.free_x1.plant_io_floor``): the plant's messages alone, sent by io_floor.py
(a bare rclpy process, no model, checks, parameters or status) to the rig's fan-out (an
answerer, one reader per observer), one run of ``duration`` s per repeat. The plant's share
above it is its own work.

A/B (``--baseline DIR``): each run is also made on the baseline's rig (this script's
``one_run`` under DIR's python, benchlib.run_on), alternating this, baseline; figures
``NAME.baseline``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from benchlib import (
    CpuPoller,
    check_alive,
    check_exit,
    end_observers,
    figure,
    issues_note,
    log,
    log_issues,
    median,
    next_domain,
    parser,
    recorded_observers,
    run_dir,
    run_on,
    serve_or_measure,
    sides,
)

SCENARIO = "paper_integrated"
NODES = ("estimator", "controller", "plant")
TARGET = 3.0  # % of a core, each node
TARGET_MS = 1.5  # ms CPU per control period, every process together
PERIOD = 0.05  # s sim, control period


def one_run(tag: str, duration: float) -> dict:
    """One free-running x1 run with observers: each process's share of a core."""
    from mpd_rig.processes.launcher import RigProcesses

    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "free", "time_scale": 1.0,
                                         "duration": duration}})
    observers = recorded_observers(rig)
    rig.wait_for = ",".join(("estimator", "controller", *observers))
    with rig:
        rig.start_rig(bag="bag")
        poller = CpuPoller(rig, (*NODES, *observers))
        check_exit(rig, "plant", poller.wait("plant", 3 * duration + 120.0))
        check_alive(rig, ("estimator", "controller"))
        if end_observers(rig, 30.0) is None:
            raise RuntimeError(f"{observers[0]} still running 30 s after the plant's end; log "
                               f"tail:\n{rig.log(observers[0])[-2000:]}")
        rig.stop_all()
        issues = log_issues(rig)
    shares, wall = poller.shares()
    return {"cpu": shares, "wall": wall, "other": poller.other_load(), "issues": issues,
            "observers": observers}


def floor_run(duration: float) -> dict:
    """One io_floor.py run (the plant's traffic, an answerer, one reader: the observer) for
    ``duration`` wall s."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain()))
    script = str(Path(__file__).with_name("io_floor.py"))
    others = [subprocess.Popen([sys.executable, script, role, str(duration + 90.0)], env=env,
                               stdout=subprocess.DEVNULL)
              for role in ("answerer", "reader")]
    try:
        out = subprocess.run([sys.executable, script, "plant", str(duration),
                              "1"], env=env, capture_output=True, text=True,
                             timeout=duration + 120.0)
    finally:
        for p in others:
            p.kill()
            p.wait()
    if out.returncode != 0:
        raise RuntimeError(f"io_floor.py plant failed ({out.returncode}): {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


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
               f"recorded (100 Hz samples, 20 Hz frames and commands); "
               f"median of {n}: {each}; target <= {TARGET:g}: "
               + ("met" if value <= TARGET else "TARGET MISSED")
               + (issues if node == "plant" else ""))
    total = sum(share(node)[0] for node in NODES)
    figure(figs, f"cpu.free_x1.total{sfx}", total, "% core",
           f"sum of the three nodes (of 200 % on this 2-core machine); other load on the "
           f"machine meanwhile {median([r['other'] for r in runs]):.2f} cores")
    observers = runs[0]["observers"]
    for obs in observers:
        value, each = share(obs)
        figure(figs, f"cpu.free_x1.observer.{obs}{sfx}", value, "% core",
               f"the {obs} in the same runs; median of {n}: {each}")
    # at x1 a wall second holds 20 control periods: % of a core / 100 * 50 ms
    every = sum(share(name)[0] for name in (*NODES, *observers))
    per_period = every / 100.0 * PERIOD * 1e3
    figure(figs, f"cpu.free_x1.ms_per_period{sfx}", per_period, "ms",
           f"CPU of every process together ({', '.join((*NODES, *observers))}) per control "
           f"period (50 ms) at x1; target <= {TARGET_MS:g} ms: "
           + ("met" if per_period <= TARGET_MS else "TARGET MISSED"))
    return figs


def measure(duration: float = 20.0, repeats: int = 2, baseline: Path | None = None) -> dict:
    runs: dict = {side: [] for side in sides(baseline)}
    floors = []
    for i in range(repeats):
        for side, done in runs.items():
            log(f"cpu ({side.label}): free-running x1 for {duration:g} s, run {i + 1}/"
                f"{repeats} ...")
            done.append(run_on(side, one_run, tag=f"cpu_free_x1_{i + 1}{side.suffix}",
                               duration=duration))
        log(f"cpu: the plant's traffic alone (io_floor.py) for {duration:g} s ...")
        floors.append(floor_run(duration))
    figs: dict = {}
    for side, done in runs.items():
        figs.update(figures(done, side.suffix))
    vals = [100 * f["cpu"] for f in floors]
    figure(figs, "cpu.free_x1.plant_io_floor", median(vals), "% core",
           f"io_floor.py: the free-running plant's messages at x1 (5-sample top-side and "
           f"truth frames at 20 Hz to 2 readers and 1, /clock at 4 Hz, commands polled), no "
           f"model, checks, parameters or status; median of {len(vals)}: "
           + ", ".join(f"{v:.1f}" for v in vals)
           + f"; {floors[-1]['frames']} frames, {floors[-1]['commands']} commands taken")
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
