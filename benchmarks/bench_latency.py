"""Figure 4: loop latency, top-side sample k to the choke command computed from it.

A probe process (latency_probe.py, EventsExecutor) subscribes to mpd/topside and
mpd/choke_command and timestamps the first arrival of each; the latency of control step k
is t(command.step == k) - t(topside step k), i.e. plant -> estimator -> controller -> probe
minus plant -> probe, as a third process on the same machine sees it (the probe's own
dispatch delay is in both stamps). A second probe (SingleThreadedExecutor, the only one that
delivers MessageInfo here) records the DDS source timestamps, which give the latency from the
plant's write of sample k to the controller's write of command k without any probe delay.
Measured free-running at time_scale 1 for 20 s (the realistic case: the loop idles between
samples) and in lock-step for 100 s (the loop runs flat out, so queueing shows). Both probes
are in the plant's wait_for.
"""

from __future__ import annotations

import json
import signal
import sys

from benchlib import (
    BENCH,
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
    percentile,
    run_dir,
)

SCENARIO = "paper_integrated"
PROBES = {"probe": ("latency_probe", "events"), "probe_src": ("latency_probe_src", "single")}
CONTROL_PERIOD = 0.05


def one_run(mode: str, duration: float) -> dict:
    from mpd_rig.launcher import RigProcesses

    params = {"plant": {"time_mode": mode, "time_scale": 1.0, "duration": duration}}
    rig = RigProcesses(run_dir(f"latency_{mode}"), next_domain(), scenario=SCENARIO,
                       params=params,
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
    lat = [cmd[k] - top[k] for k in sorted(cmd) if k in top]
    src = json.loads((rig.workdir / "probe_src.json").read_text())
    top_src = {int(k): v for k, v in src["topside_src"].items()}
    cmd_src = {int(k): v for k, v in src["command_src"].items()}
    lat_src = [cmd_src[k] - top_src[k] for k in sorted(cmd_src) if k in top_src]
    return {"lat": lat, "lat_src": lat_src, "commands": len(cmd), "topside": len(top),
            "orphans": sum(1 for k in cmd if k not in top), "duplicates": data["duplicates"],
            "expected_cmd": int(round(duration / CONTROL_PERIOD)) + 1,
            "expected_top": int(round(duration / 0.01)) + 1, "issues": issues,
            "other": poller.other_load()}


def describe(r: dict) -> str:
    parts = [f"{len(r['lat'])} control steps", f"max {1e3 * max(r['lat']):.2f} ms"
             if r["lat"] else "no latencies"]
    if r["commands"] < r["expected_cmd"]:
        parts.append(f"ONLY {r['commands']} of {r['expected_cmd']} commands seen")
    if r["topside"] < r["expected_top"]:
        parts.append(f"ONLY {r['topside']} of {r['expected_top']} top-side samples seen")
    if r["orphans"]:
        parts.append(f"{r['orphans']} commands without their sample")
    if r["duplicates"]:
        parts.append(f"{r['duplicates']} re-sent messages ignored")
    parts.append(f"other load {r['other']:.2f} cores")
    return "; ".join(parts) + issues_note(r["issues"])


def measure(free_duration: float = 20.0, lockstep_duration: float = 100.0) -> dict:
    figs: dict = {}
    log(f"latency: free-running x1 for {free_duration:g} s ...")
    free = one_run("free", free_duration)
    log(f"latency: lock-step for {lockstep_duration:g} s sim ...")
    lock = one_run("lockstep", lockstep_duration)
    for tag, r, what in (("free_x1", free, f"free-running x1, {free_duration:g} s"),
                         ("lockstep", lock, f"lock-step, {lockstep_duration:g} s sim")):
        lat = r["lat"]
        figure(figs, f"latency.{tag}.p50", 1e3 * percentile(lat, 50), "ms",
               f"topside k -> command k at a probe, {what}; " + describe(r))
        figure(figs, f"latency.{tag}.p99", 1e3 * percentile(lat, 99), "ms",
               f"p90 {1e3 * percentile(lat, 90):.2f} ms, min {1e3 * min(lat):.2f} ms"
               if lat else "")
        src = r["lat_src"]
        for q in (50, 99):
            figure(figs, f"latency.{tag}.publish_p{q}", 1e3 * percentile(src, q), "ms",
                   f"plant's write of sample k -> controller's write of command k (DDS source "
                   f"timestamps, no probe delay), {len(src)} control steps"
                   + (f", max {1e3 * max(src):.2f} ms" if src and q == 99 else ""))
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--free-duration", type=float, default=20.0)
    p.add_argument("--lockstep-duration", type=float, default=100.0)
    args = p.parse_args()
    emit(measure(args.free_duration, args.lockstep_duration), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
