"""Figure 4: loop latency, the plant's write of control step k to the controller's command k.

The latency of control step k is from the plant's write of the top-side frame whose newest
(last) sample is k to the controller's write of the choke command with ``step == k`` (on a
rig of a message per sample, the baseline's: from the write of sample k). A probe process
(latency_probe.py, SingleThreadedExecutor, the only one that delivers MessageInfo here)
records the DDS source timestamps of both (the writers' system clock), so the figure is
``command_src[k] - topside_src[k]``, plant -> estimator -> controller without any probe delay.
A second probe (EventsExecutor) timestamps their arrival: command arrival minus top-side
arrival is the loop latency as a third process on the same machine sees it (its own dispatch
delay is in both stamps; figures ``.probe_p*``). Measured free-running at time_scale 1 for
30 s (the realistic case: the loop idles between frames) and in lock-step for 100 s sim (the
loop runs flat out, so queueing shows). Both probes are in the plant's wait_for. Target:
p99 < 2 ms in both. ``p99_settled`` is the p99 without the first second of sim time: in
some free-running runs a start-up stall of a few hundred ms delays a dozen commands there.

A/B (``--baseline DIR``): each run is also made on the baseline's rig (this script's
``one_run`` under DIR's python, benchlib.run_on), this then baseline per mode; figures
``NAME.baseline``.
"""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path

from benchlib import (
    BENCH,
    CpuPoller,
    check_alive,
    check_exit,
    figure,
    issues_note,
    log,
    log_issues,
    next_domain,
    parser,
    percentile,
    run_dir,
    run_on,
    serve_or_measure,
    sides,
)

SCENARIO = "paper_integrated"
PROBES = {"probe": ("latency_probe", "events"), "probe_src": ("latency_probe_src", "single")}
CONTROL_PERIOD = 0.05  # s
DT = 0.01  # s, plant sample period
TARGET_P99 = 2.0  # ms
SETTLED = 1.0  # s sim: the steady-state figures leave out the control steps before this


def one_run(tag: str, mode: str, duration: float) -> dict:
    """One run with both probes; the latencies [s] per control step and the counts."""
    from mpd_rig.processes.launcher import RigProcesses

    params = {"plant": {"time_mode": mode, "time_scale": 1.0, "duration": duration}}
    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO, params=params,
                       wait_for=("estimator", "controller", *(n for n, _ in PROBES.values())))
    with rig:
        rig.start_node("estimator")
        rig.start_node("controller")
        for proc, (name, executor) in PROBES.items():
            rig.start(proc, [sys.executable, str(BENCH / "latency_probe.py"), "--out",
                             str(rig.workdir / f"{proc}.json"), "--name", name,
                             "--executor", executor])
        rig.start_node("plant")
        poller = CpuPoller(rig, ("estimator", "controller", "plant", *PROBES))
        check_exit(rig, "plant", poller.wait("plant", 3 * duration + 120.0))
        check_alive(rig, ("estimator", "controller", *PROBES))
        for proc in PROBES:
            check_exit(rig, proc, rig.stop(proc, signal.SIGTERM))
        rig.stop_all()
        issues = log_issues(rig)
    data = json.loads((rig.workdir / "probe.json").read_text())
    top = {int(k): v for k, v in data["topside"].items()}
    cmd = {int(k): v for k, v in data["command"].items()}
    src = json.loads((rig.workdir / "probe_src.json").read_text())
    top_src = {int(k): v for k, v in src["topside_src"].items()}
    cmd_src = {int(k): v for k, v in src["command_src"].items()}
    controls = int(round(duration / CONTROL_PERIOD)) + 1
    src_steps = [k for k in sorted(cmd_src) if k in top_src]
    return {"lat": [cmd[k] - top[k] for k in sorted(cmd) if k in top],
            "lat_src": [cmd_src[k] - top_src[k] for k in src_steps],
            "lat_src_steps": src_steps,
            "commands": len(cmd), "topside": len(top), "frames": data["frames"],
            "orphans": sum(1 for k in cmd if k not in top), "duplicates": data["duplicates"],
            "expected_cmd": controls,
            "expected_top": controls if data["frames"] else int(round(duration / DT)) + 1,
            "issues": issues, "other": poller.other_load()}


def describe(r: dict) -> str:
    what = "top-side frames" if r["frames"] else "top-side samples"
    parts = [f"{len(r['lat_src'])} control steps"]
    if len(r["lat_src"]) < r["expected_cmd"]:
        parts.append(f"ONLY {len(r['lat_src'])} of {r['expected_cmd']} with both source "
                     "timestamps")
    if r["commands"] < r["expected_cmd"]:
        parts.append(f"ONLY {r['commands']} of {r['expected_cmd']} commands seen")
    if r["topside"] < r["expected_top"]:
        parts.append(f"ONLY {r['topside']} of {r['expected_top']} {what} seen")
    if r["orphans"]:
        parts.append(f"{r['orphans']} commands without their top-side message")
    if r["duplicates"]:
        parts.append(f"{r['duplicates']} re-sent messages ignored")
    parts.append(f"other load {r['other']:.2f} cores")
    return "; ".join(parts) + issues_note(r["issues"])


def figures(tag: str, what: str, r: dict, sfx: str) -> dict:
    """The latency figures of one run (names suffixed ``sfx``)."""
    figs: dict = {}
    src, lat = r["lat_src"], r["lat"]
    p99 = 1e3 * percentile(src, 99)
    figure(figs, f"latency.{tag}.p50{sfx}", 1e3 * percentile(src, 50), "ms",
           f"plant's write of the top-side frame ending at control step k -> controller's "
           f"write of command k (DDS source timestamps), {what}; " + describe(r))
    figure(figs, f"latency.{tag}.p99{sfx}", p99, "ms",
           (f"p90 {1e3 * percentile(src, 90):.2f} ms, max {1e3 * max(src):.2f} ms; " if src
            else "") + f"target < {TARGET_P99:g} ms: "
           + ("met" if p99 < TARGET_P99 else "TARGET MISSED"))
    settled = [v for k, v in zip(r["lat_src_steps"], src, strict=True) if k * DT >= SETTLED]
    if settled:
        figure(figs, f"latency.{tag}.p99_settled{sfx}", 1e3 * percentile(settled, 99), "ms",
               f"as p99, without the control steps of the first {SETTLED:g} s of sim time "
               f"(start-up), {len(settled)} control steps, max {1e3 * max(settled):.2f} ms")
    for q in (50, 99):
        figure(figs, f"latency.{tag}.probe_p{q}{sfx}", 1e3 * percentile(lat, q), "ms",
               "arrival of command k minus arrival of its top-side message at an "
               f"EventsExecutor probe (a third process's view), {len(lat)} control steps"
               + (f", max {1e3 * max(lat):.2f} ms" if lat and q == 99 else ""))
    return figs


def measure(free_duration: float = 30.0, lockstep_duration: float = 100.0,
            baseline: Path | None = None) -> dict:
    figs: dict = {}
    for tag, mode, duration, what in (
            ("free_x1", "free", free_duration, f"free-running x1, {free_duration:g} s"),
            ("lockstep", "lockstep", lockstep_duration,
             f"lock-step, {lockstep_duration:g} s sim")):
        for side in sides(baseline):
            log(f"latency ({side.label}): {what} ...")
            r = run_on(side, one_run, tag=f"latency_{mode}{side.suffix}", mode=mode,
                       duration=duration)
            figs.update(figures(tag, what, r, side.suffix))
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0], baseline=True)
    p.add_argument("--free-duration", type=float, default=30.0)
    p.add_argument("--lockstep-duration", type=float, default=100.0)
    args = p.parse_args()
    return serve_or_measure(args, globals(), lambda: measure(
        args.free_duration, args.lockstep_duration, args.baseline))


if __name__ == "__main__":
    raise SystemExit(main())
