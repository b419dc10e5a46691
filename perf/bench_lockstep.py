"""Figure 2 (and the lock-step half of figure 5): the lock-step ROS rig with its observers.

The rig of paper_integrated as it is used: plant (``time_mode=lockstep``, ``duration=400`` s
sim, 40001 steps), estimator, controller and the recorded run's observer (the recorder,
writing the bag and the CSV; on code from before the one observer, a baseline: the monitor
and the recorder), each its own process, the plant waiting for all of them
(``RigProcesses.start_rig(bag=...)``). Throughput is measured from the plant's own log
timestamps, from "all nodes matched: starting time" to "duration 400 s reached", so process
start-up and discovery are not counted (nor the observers' drain after the plant's end,
reported in the note). Second figure: the same loop without the observers. utime+stime of
each process is polled from /proc every 0.2 s (CPU share over the running window; CPU per
control period = the processes' CPU over the window / its control periods).

The ceiling: the bare three-process loop with the rig's message types (ceiling_loop.py: one
frame in and out per node and control period, nothing else) for as many control periods,
run in the same repeats, interleaved with the rig's runs. Each of ``--repeats`` (default 5)
repeats runs with, then without the observers (on each side), then the ceiling; medians are
reported, and every throughput and CPU figure also as a ratio to the ceiling's median of the
same invocation (``.to_ceiling``).

Time held for observers: the plant holds time while the monitor or the recorder lags more than
``observer_max_lag`` steps (set explicitly to 2000, the plant's default). The figure is the
plant's own "held time for lagging observers" log line. A rig whose plant does not write it
(e.g. a baseline from before it) is measured from outside with ``--hold-probe``: a passive
probe (hold_probe.py, then in every observer run on both sides, so the A/B stays fair; it
costs some 4-7 % of a core, in the note) finds the stalls of the plant's /clock and the
observers' lag during each, and the stalls with an observer lagging that far are the holds;
where the plant logs it too, the note gives both. Without the probe such a rig's figure is
n/a.

Profile: one more run with observers (100 s sim, not counted in the figures), every process
under cProfile (profile_node.py, main-thread CPU time); each one's top 5 functions by own
time go to results/lockstep_profile.txt, whose path is the value of the figure
``lockstep.profile`` (the full profiles stay in results/runs/lockstep_profile/profile/).

A/B (``--baseline DIR``): every counted run is also made on the baseline's installed rig (this
script's ``one_run`` under DIR's python, see benchlib.run_on), alternating this, baseline per
run, so both share the machine's conditions; figures ``NAME.baseline``. The baseline is not
profiled. ``--compare-executors`` adds, on each side, the runs without observers with every
node under rclpy's SingleThreadedExecutor (st_node.py).
Live view (``--live``, this checkout only): each repeat adds two runs with the observer's live
view (``run_rig.sh --live``): one with no client, one with a Foxglove client subscribed to
every channel before time starts (live_client.py, as Foxglove with the layout open; its CPU is
not counted), against the runs with observers of the same repeats: the live view's cost, as
the observer's CPU per plant step and the throughput. The speed figures above are measured
without it.
"""

from __future__ import annotations

import dataclasses
import json
import pstats
import re
import signal
import sys
import time
from pathlib import Path

from benchlib import (
    BENCH,
    RESULTS,
    ROOT,
    CpuPoller,
    Figures,
    check_alive,
    check_exit,
    emit,
    end_observers,
    figure,
    issues_note,
    log,
    log_issues,
    log_time,
    median,
    next_domain,
    node_argv,
    parser,
    recorded_observers,
    run_dir,
    run_on,
    run_window,
    serve_call,
    sides,
)

SCENARIO = "paper_integrated"
DURATION = 400.0  # s sim
PROFILE_DURATION = 100.0  # s sim
DT = 0.01  # s, plant sample period
NODES = ("estimator", "controller", "plant")
PERIOD = 0.05  # s sim, control period
MAX_LAG = 2000  # steps: the plant's observer_max_lag (its default, set explicitly)
LAG_SLACK = 0.1  # s sim: observer reports are up to 100 steps old (ProgressReporter)
TARGET_STEPS, TARGET_RTF = 5000.0, 50.0
TARGET_TO_CEILING = 0.6  # lock-step with recording against the ceiling of the same run
TARGET_CPU_MS = 1.5  # ms CPU per control period, every process together
TARGET_P99_MS = 2.0  # ms, loop latency p99 (bench_latency.py; the ceiling's here)
RUN_TIMEOUT = 300.0  # s wall
DRAIN_TIMEOUT = 60.0  # s wall for the monitor to finish after the plant
PROFILE_TXT = RESULTS / "lockstep_profile.txt"


def start_live(rig, client: bool) -> None:
    """Start the recorded rig as ``start_rig`` does, its observer with the live view on a free
    port; with ``client``, live_client.py subscribed to every channel before the plant."""
    from mpd_rig.processes.launcher import executable, wait_until

    plan = dataclasses.replace(rig.run_plan("timeseries.csv", "bag"), live="127.0.0.1:0")
    observer = plan.follower()
    *others, (plant, plant_args) = plan.plan()
    for node, arguments in others:
        rig.start(node.name, [executable(node.executable), *arguments])
    if client:
        wait_until(lambda: "live view on ws://" in rig.log(observer), 60.0,
                   "the observer's live view")
        url = re.search(r"live view on (ws://\S+)", rig.log(observer))[1]
        rig.start("live_client", [sys.executable, str(BENCH / "live_client.py"), url,
                                  "--out", str(rig.workdir / "live_client.json")])
        wait_until(lambda: rig.log(observer).count("subscribed to /mpd/live/") == 6, 60.0,
                   "the live client's subscriptions")
    rig.start(plant.name, [executable(plant.executable), *plant_args])


def start(rig, observers: bool, executor: str, profile: Path | None, live: str = "") -> None:
    """Start the rig's processes, the plant last: as ``RigProcesses.start_rig`` does (with
    the observer's live view, ``live`` "idle", and a client of it, "client"), or with the
    three nodes under st_node.py (``executor='single'``, no observers), or with every
    process under cProfile (``profile``: the folder of the profiles)."""
    if live:
        start_live(rig, live == "client")
        return
    if executor == "events" and profile is None:
        if observers:  # estimator, controller, the observer(s), plant
            rig.start_rig(bag="bag")
        else:
            for node in NODES:
                rig.start_node(node)
        return
    if observers and profile is None:
        raise ValueError("the observers run only with the EventsExecutor")

    def argv(node: str) -> list[str]:
        return node_argv(rig, node, executor, None if profile is None else profile / node)

    rig.start("estimator", argv("estimator"))
    rig.start("controller", argv("controller"))
    if observers:
        wrap = [sys.executable, str(BENCH / "profile_node.py")]
        for node, arguments in rig.run_plan("timeseries.csv", "bag").plan():
            if node.observer:
                rig.start(node.name, [*wrap, str(profile / node.name), node.name, *arguments])
    rig.start("plant", argv("plant"))


def one_run(tag: str, observers: bool, executor: str = "events", duration: float = DURATION,
            profile: bool = False, probe: bool = False, live: str = "") -> dict:
    """One lock-step run: steps/s, RTF, CPU shares, holds for observers (also seen by
    hold_probe.py if ``probe``), log issues; ``live``: with the observer's live view ("idle":
    no client; "client": live_client.py, whose counts go to ``live_received``)."""
    from mpd_rig.processes.launcher import RigProcesses

    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO,
                       params={"plant": {"time_mode": "lockstep", "duration": duration,
                                         "observer_max_lag": MAX_LAG}})
    watched = tuple(recorded_observers(rig)) if observers else ()
    rig.wait_for = ",".join(("estimator", "controller", *watched))
    probe = probe and observers
    names = (*NODES, *watched, *(("hold_probe",) if probe else ()))
    drain = None
    with rig:
        if probe:  # first, so that it has matched the plant's /clock when time starts
            rig.start("hold_probe", [sys.executable, str(BENCH / "hold_probe.py"), "--out",
                                     str(rig.workdir / "hold_probe.json")])
        if profile:
            (rig.workdir / "profile").mkdir()
        start(rig, observers, executor, rig.workdir / "profile" if profile else None, live)
        poller = CpuPoller(rig, names)
        check_exit(rig, "plant", poller.wait("plant", RUN_TIMEOUT))
        plant_end = time.monotonic()
        check_alive(rig, ("estimator", "controller"))
        if observers:
            if end_observers(rig, DRAIN_TIMEOUT) is None:
                raise RuntimeError(f"{watched[0]} still running {DRAIN_TIMEOUT:g} s after the "
                                   f"plant's end; log tail:\n{rig.log(watched[0])[-2000:]}")
            drain = time.monotonic() - plant_end
        if probe:
            check_exit(rig, "hold_probe", rig.stop("hold_probe", signal.SIGTERM))
        if live == "client":
            check_exit(rig, "live_client", rig.wait("live_client", DRAIN_TIMEOUT))
        rig.stop_all()
        issues = log_issues(rig)
    plant_log = rig.log("plant")
    wall = run_window(plant_log)
    steps = int(round(duration / DT)) + 1  # samples 0..N, each integrated once
    shares, cpu_wall = poller.shares()
    # the observer that writes the time series: the first (the monitor beside a recorder)
    wrote = re.search(r"wrote (\d+) samples", rig.log(watched[0])) if observers else None
    held_log = re.search(r"held time for lagging observers: ([\d.]+) s", plant_log)
    r = {"wall": wall, "steps": steps, "steps_per_s": steps / wall, "rtf": steps * DT / wall,
         "cpu": shares, "cpu_wall": cpu_wall, "issues": issues, "other": poller.other_load(),
         "drain": drain, "monitor_samples": int(wrote[1]) if wrote else None,
         "held_logged": float(held_log[1]) if held_log else None,
         "dir": str(rig.workdir), "holds": None, "observers": list(watched)}
    if live == "client":
        r["live_received"] = json.loads((rig.workdir / "live_client.json").read_text())
    if probe:
        r["holds"] = holds(json.loads((rig.workdir / "hold_probe.json").read_text()),
                           log_time(plant_log, "all nodes matched: starting time"),
                           log_time(plant_log, "reached"))
    return r


def holds(probe: dict, t0: float, t1: float) -> dict:
    """The probe's /clock stalls within the plant's window [t0, t1] (epoch s): those with an
    observer lagging observer_max_lag (the holds) and the others."""
    held, other = [], []
    for a, b, lag in probe["stalls"]:
        a, b = max(a, t0), min(b, t1)
        if b > a:
            (held if lag >= MAX_LAG * DT - LAG_SLACK else other).append(b - a)
    return {"held_s": sum(held), "held_n": len(held), "held_max": max(held, default=0.0),
            "other_s": sum(other), "other_n": len(other), "first_clock": probe["first_clock"],
            "clocks": probe["clocks"]}


def profile_run() -> tuple[Path, dict[str, str]]:
    """The profiled run (observers, PROFILE_DURATION s sim); writes PROFILE_TXT. Its path and
    each process's function with the most own time."""
    r = one_run("lockstep_profile", observers=True, duration=PROFILE_DURATION, profile=True)
    folder = Path(r["dir"]) / "profile"
    lines = [f"Lock-step recorded rig ({', '.join(r['observers'])}), {PROFILE_DURATION:g} s sim of "
             f"{SCENARIO}, every process under cProfile (profile_node.py: CPU time of its main "
             "thread over its whole life, start-up included; blocked time does not count); "
             f"{r['steps_per_s']:.0f} steps/s under the profiler (not a throughput figure).",
             "Per process: the 5 functions with the most own CPU time. Full profiles: "
             f"{folder}/*.prof (pstats) and *.txt.", ""]
    first = {}
    for name in (*NODES, *r["observers"]):
        total, rows = top_functions(folder / f"{name}.prof")
        lines += [f"== {name}: {total:.2f} s CPU profiled", "   own s   share     calls  function",
                  *(f"{own:8.2f}  {100 * own / total:5.1f} %  {calls:8d}  {func}"
                    for own, calls, func in rows), ""]
        own, _, func = rows[0]
        first[name] = f"{func.split(' (')[0]} {100 * own / total:.0f}%"
    PROFILE_TXT.write_text("\n".join(lines), encoding="utf-8")
    return PROFILE_TXT, first


def top_functions(prof: Path, n: int = 5) -> tuple[float, list[tuple[float, int, str]]]:
    """Of a pstats file: the total own time [s] and the ``n`` functions with the most own
    time as (own s, calls, "name (file:line)")."""
    stats = pstats.Stats(str(prof))
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:n]
    out = []
    for (file, line, func), (_, calls, own, _, _) in rows:
        where = "built-in" if file == "~" else f"{re.sub(r'.*/site-packages/', '', file)}:{line}"
        out.append((own, calls, f"{func} ({where})"))
    return stats.total_tt, out


def cpu_text(r: dict) -> str:
    return ", ".join(f"{n} {100 * v:.0f}%" for n, v in r["cpu"].items())


def each(runs: list[dict], key: str = "steps_per_s") -> str:
    """The runs' values of ``key``, e.g. '4012, 3980, 4105'."""
    return ", ".join(f"{r[key]:.0f}" for r in runs)


def middle(runs: list[dict]) -> dict:
    """The run with the median throughput."""
    return sorted(runs, key=lambda r: r["steps_per_s"])[len(runs) // 2]


def held(obs: list[dict]) -> tuple[float | None, str]:
    """Median wall time [s] the plant held for lagging observers and the note: from the
    plant's own log line where it writes one, else from hold_probe.py if it ran (its view in
    the note either way), else None."""
    logged = [r["held_logged"] for r in obs]
    what = f"wall time the plant held for a lagging observer, median of {len(obs)} runs"
    if None not in logged:
        value = median(logged)
        what += ", from the plant's log: " + ", ".join(f"{v:.2f} s" for v in logged)
    else:
        value = None
        what += " (the plant does not log it)"
    h = [r["holds"] for r in obs if r["holds"] is not None]
    if not h:
        return value, what + ("" if value is not None else
                              "; not measured (--hold-probe measures it from outside)")
    probe = ", ".join(f"{x['held_s']:.2f} s in {x['held_n']} holds (longest "
                      f"{1e3 * x['held_max']:.0f} ms)" for x in h)
    other = ", ".join(f"{x['other_s']:.2f} s in {x['other_n']}" for x in h)
    cpu = 100 * median([r["cpu"]["hold_probe"] for r in obs])
    late = [x["first_clock"] for x in h if x["first_clock"] is None or x["first_clock"] > 1.0]
    return (median([x["held_s"] for x in h]) if value is None else value,
            f"{what}; seen from outside by hold_probe.py (/clock stalls with an observer "
            f"{MAX_LAG} steps behind; its CPU {cpu:.1f}% core): {probe}; other /clock stalls "
            f"> 10 ms: {other}"
            + (f"; PROBE MISSED THE START (first /clock at {late} s)" if late else ""))


def ceiling_run(tag: str, duration: float = DURATION) -> dict:
    """One run of the bare loop (ceiling_loop.py) for the control periods of ``duration``:
    steps/s and RTF as the rig's are timed (the plant's log lines), CPU shares, latency."""
    from mpd_rig.processes.launcher import RigProcesses

    periods = round(duration / PERIOD)
    rig = RigProcesses(run_dir(tag), next_domain())
    script = str(BENCH / "ceiling_loop.py")
    with rig:
        for role in ("estimator", "controller"):
            rig.start(role, [sys.executable, script, role])
        rig.start("plant", [sys.executable, script, "plant", "--periods", str(periods),
                            "--out", str(rig.workdir / "ceiling.json")])
        poller = CpuPoller(rig, NODES)
        check_exit(rig, "plant", poller.wait("plant", RUN_TIMEOUT))
        check_alive(rig, ("estimator", "controller"))
        rig.stop_all()
        issues = log_issues(rig)
    wall = run_window(rig.log("plant"))
    shares, cpu_wall = poller.shares()
    result = json.loads((rig.workdir / "ceiling.json").read_text())
    steps = periods * round(PERIOD / DT) + 1  # as the rig's: samples 0..N
    return {"wall": wall, "steps": steps, "steps_per_s": steps / wall,
            "rtf": periods * PERIOD / wall, "cpu": shares, "cpu_wall": cpu_wall,
            "issues": issues, "other": poller.other_load(), "drain": None,
            "p99_ms": result["latency_p99_ms"], "p50_ms": result["latency_p50_ms"]}


def cpu_ms_per_period(r: dict) -> float:
    """ms of CPU per control period, every process of the run together (the probe not)."""
    total = sum(v for n, v in r["cpu"].items() if n != "hold_probe")
    return 1e3 * total * PERIOD / r["rtf"]


def figures(obs: list[dict], bare: list[dict], single: list[dict], sfx: str,
            ceiling: float) -> Figures:
    """The figures of one side's runs (names suffixed ``sfx``); ``ceiling``: the median RTF
    of the bare loop in the same invocation."""
    figs: Figures = {}
    steps = median([r["steps_per_s"] for r in obs])
    rtf = median([r["rtf"] for r in obs])
    to_ceiling = rtf / ceiling
    verdict = "met" if steps >= TARGET_STEPS and rtf >= TARGET_RTF else "TARGET MISSED"
    lost = [r["monitor_samples"] for r in obs if r["monitor_samples"] != r["steps"]]
    watched = obs[0]["observers"]
    figure(figs, f"lockstep.steps_per_s{sfx}", steps, "steps/s",
           f"median of {len(obs)}: {each(obs)}; 100 Hz plant, 20 Hz control, recorded "
           f"({' and '.join(watched)}: bag and CSV); target >= {TARGET_STEPS:g}: {verdict}; "
           f"observer done {median([r['drain'] for r in obs]):.1f} s after the plant; other "
           f"load {median([r['other'] for r in obs]):.2f} cores"
           + (f"; CSV WROTE {lost} SAMPLES, not {obs[0]['steps']}" if lost else "")
           + issues_note([i for r in obs for i in r["issues"]]))
    figure(figs, f"lockstep.rtf{sfx}", rtf, "x",
           f"sim s per wall s ({DURATION:g} s sim / wall from 'starting time' to 'duration "
           f"... reached'), recorded; " + ", ".join(f"x{r['rtf']:.1f}" for r in obs)
           + f"; target >= {TARGET_RTF:g}x: {verdict}")
    figure(figs, f"lockstep.rtf.to_ceiling{sfx}", to_ceiling, "",
           f"lockstep.rtf / the bare loop's median RTF in this invocation (x{ceiling:.1f}); "
           f"target >= {TARGET_TO_CEILING:g}: "
           + ("met" if to_ceiling >= TARGET_TO_CEILING else "TARGET MISSED"))
    figure(figs, f"lockstep.wall_{DURATION:g}s{sfx}", median([r["wall"] for r in obs]), "s",
           "median wall time of the recorded run (start-up and discovery excluded)")
    value, note = held(obs)
    figure(figs, f"lockstep.observer_hold{sfx}", value, "s", note)
    for node in (*NODES, *watched):
        vals = [r["cpu"][node] for r in obs]
        figure(figs, f"cpu.lockstep.{node}{sfx}", 100 * median(vals), "% core",
               f"utime+stime / wall over the running window (~{obs[0]['cpu_wall']:.0f} s); "
               f"median of the {len(obs)} recorded runs: "
               + ", ".join(f"{100 * v:.0f}" for v in vals))
    total = sum(100 * median([r["cpu"][x] for r in obs]) for x in (*NODES, *watched))
    figure(figs, f"cpu.lockstep.total{sfx}", total, "% core",
           f"sum of the {len(NODES) + len(watched)} processes above (of 200 % on this 2-core "
           "machine)")
    per_period = median([cpu_ms_per_period(r) for r in obs])
    figure(figs, f"cpu.lockstep.ms_per_period{sfx}", per_period, "ms",
           f"CPU of every process together per control period (50 ms sim), recorded; median "
           f"of {len(obs)}: " + ", ".join(f"{cpu_ms_per_period(r):.2f}" for r in obs)
           + f"; target <= {TARGET_CPU_MS:g} ms: "
           + ("met" if per_period <= TARGET_CPU_MS else "TARGET MISSED"))
    b_steps = median([r["steps_per_s"] for r in bare])
    b_rtf = median([r["rtf"] for r in bare])
    figure(figs, f"lockstep.no_observers.steps_per_s{sfx}", b_steps, "steps/s",
           f"the same loop without observers; median of {len(bare)}: "
           f"{each(bare)}; x{b_rtf:.1f}, {b_rtf / ceiling:.2f} of the ceiling; CPU of the "
           f"median run {cpu_text(middle(bare))}; other load "
           f"{median([r['other'] for r in bare]):.2f} cores"
           + issues_note([i for r in bare for i in r["issues"]]))
    figure(figs, f"lockstep.no_observers.rtf.to_ceiling{sfx}", b_rtf / ceiling, "",
           f"x{b_rtf:.1f} without observers / the bare loop's x{ceiling:.1f}")
    if single:
        s_steps = median([r["steps_per_s"] for r in single])
        figure(figs, f"lockstep.no_observers.single_threaded.steps_per_s{sfx}", s_steps,
               "steps/s", f"without observers, SingleThreadedExecutor in all three nodes "
               f"(st_node.py); median of {len(single)}: {each(single)}; "
               f"{s_steps / b_steps:.2f}x the EventsExecutor figure; CPU of the median run "
               f"{cpu_text(middle(single))}"
               + issues_note([i for r in single for i in r["issues"]]))
    return figs


def ceiling_figures(runs: list[dict]) -> Figures:
    """The bare loop's figures (the ceiling of this invocation)."""
    figs: Figures = {}
    rtf = median([r["rtf"] for r in runs])
    figure(figs, "lockstep.ceiling.rtf", rtf, "x",
           "the bare three-process loop with the rig's message types (ceiling_loop.py: a "
           "5-sample TopsideFrame, an estimate frame and a command per control period, "
           f"nothing else), interleaved with the rig's runs; median of {len(runs)}: "
           + ", ".join(f"x{r['rtf']:.1f}" for r in runs)
           + f"; other load {median([r['other'] for r in runs]):.2f} cores"
           + issues_note([i for r in runs for i in r["issues"]]))
    figure(figs, "lockstep.ceiling.steps_per_s", median([r["steps_per_s"] for r in runs]),
           "steps/s", "as lockstep.steps_per_s, of the bare loop")
    figure(figs, "cpu.lockstep.ceiling.ms_per_period",
           median([cpu_ms_per_period(r) for r in runs]), "ms",
           "CPU of the bare loop's three processes per control period; CPU of the median run "
           + cpu_text(middle(runs)))
    figure(figs, "latency.lockstep.ceiling.p99", median([r["p99_ms"] for r in runs]), "ms",
           "the bare loop's plant: frame written to its command taken, p99 (median of runs; "
           f"p50 {median([r['p50_ms'] for r in runs]):.2f} ms); the rig's: latency.lockstep.*")
    return figs


def observer_ms_per_step(r: dict) -> float:
    """The observer's CPU per plant step (ms) over the running window."""
    return 1e3 * r["cpu"][r["observers"][0]] * r["wall"] / r["steps"]


def live_figures(obs: list[dict], live: dict[str, list[dict]]) -> Figures:
    """The live view's cost: throughput and the observer's CPU per step, idle and with a
    client, against the runs with observers of the same repeats."""
    figs: Figures = {}
    base_rtf = median([r["rtf"] for r in obs])
    base_cpu = median([observer_ms_per_step(r) for r in obs])
    figure(figs, "lockstep.live.observer_ms_per_step.off", base_cpu, "ms",
           "the observer's CPU per plant step without the live view (the same repeats)")
    for kind, runs in live.items():
        rtf = median([r["rtf"] for r in runs])
        cpu = median([observer_ms_per_step(r) for r in runs])
        figure(figs, f"lockstep.live.{kind}.rtf", rtf, "x",
               f"lock-step with the live view ({kind}); {rtf / base_rtf:.2f} of the runs "
               "without it")
        figure(figs, f"lockstep.live.{kind}.observer_ms_per_step", cpu, "ms",
               f"the observer's CPU per plant step with the live view ({kind}): "
               f"{cpu - base_cpu:+.3f} ms against the runs without it")
    received = [r["live_received"]["received"] for r in live.get("client", [])]
    if received:
        figure(figs, "lockstep.live.client.received", min(min(x.values()) for x in received),
               "messages", "the fewest messages the client took on one channel in a run (of "
               f"{obs[0]['steps']} rows)")
    return figs


def measure(repeats: int = 5, compare: bool = False, baseline: Path | None = None,
            profile: bool = True, probe: bool = False, live: bool = False) -> Figures:
    runs = {s: {"obs": [], "bare": [], "single": []} for s in sides(baseline)}
    live_runs: dict[str, list[dict]] = {"idle": [], "client": []} if live else {}
    ceiling: list[dict] = []
    variants = [("obs", True, "events"), ("bare", False, "events")]
    if compare:
        variants.append(("single", False, "single"))
    for i in range(repeats):
        for kind, observers, executor in variants:
            for side in runs:
                r = run_on(side, one_run, tag=f"lockstep_{kind}_{i + 1}{side.suffix}",
                           observers=observers, executor=executor, probe=probe)
                held = (f"; held {r['held_logged']:.2f} s (plant's log)"
                        if r["held_logged"] is not None else "")
                if r["holds"]:
                    held += (f"; hold_probe: held {r['holds']['held_s']:.2f} s in "
                             f"{r['holds']['held_n']}")
                log(f"lock-step {kind} ({side.label}) run {i + 1}/{repeats}: {r['wall']:.2f} "
                    f"s wall, {r['steps_per_s']:.0f} steps/s, x{r['rtf']:.1f}, CPU "
                    f"{cpu_text(r)} ({cpu_ms_per_period(r):.2f} ms per period); other load "
                    f"{r['other']:.2f} cores{held}")
                runs[side][kind].append(r)
        for kind, kept in live_runs.items():
            r = one_run(f"lockstep_live_{kind}_{i + 1}", True, live=kind)
            log(f"lock-step with the live view ({kind}) run {i + 1}/{repeats}: x{r['rtf']:.1f}, "
                f"observer {observer_ms_per_step(r):.3f} ms per step")
            kept.append(r)
        r = ceiling_run(f"lockstep_ceiling_{i + 1}")
        log(f"lock-step ceiling run {i + 1}/{repeats}: x{r['rtf']:.1f}, CPU {cpu_text(r)} "
            f"({cpu_ms_per_period(r):.2f} ms per period), p99 {r['p99_ms']:.2f} ms; other "
            f"load {r['other']:.2f} cores")
        ceiling.append(r)
    figs = ceiling_figures(ceiling)
    top = figs["lockstep.ceiling.rtf"]["value"]
    for side, by_kind in runs.items():
        figs.update(figures(by_kind["obs"], by_kind["bare"], by_kind["single"], side.suffix,
                            top))
    if live_runs:
        this = next(iter(runs))
        figs.update(live_figures(runs[this]["obs"], live_runs))
    if profile:
        log(f"lock-step: profiled run ({PROFILE_DURATION:g} s sim) ...")
        path, first = profile_run()
        figure(figs, "lockstep.profile", str(path.relative_to(ROOT)), "",
               "top 5 functions by own CPU time of each process in a cProfile run with "
               "observers (not counted above); the first of each: "
               + ", ".join(f"{name} {f}" for name, f in first.items()))
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0], baseline=True)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--compare-executors", action="store_true",
                   help="also run without observers under SingleThreadedExecutor")
    p.add_argument("--no-profile", action="store_true", help="skip the profiled run")
    p.add_argument("--hold-probe", action="store_true",
                   help="also measure the holds for observers from outside (hold_probe.py)")
    p.add_argument("--live", action="store_true", help="also runs with the observer's live "
                   "view, without and with a Foxglove client: its cost")
    args = p.parse_args()
    if args.call:
        return serve_call(args, globals())
    emit(measure(args.repeats, args.compare_executors, args.baseline, not args.no_profile,
                 args.hold_probe, args.live), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
