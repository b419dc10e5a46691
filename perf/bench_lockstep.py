"""Figure 2 (and the lock-step half of figure 5): the lock-step ROS rig with its observers.

The rig of paper_integrated as it is used: plant (``time_mode=lockstep``, ``duration=400`` s
sim, 40001 steps), estimator, controller, the monitor (``--csv``) and the recorder (a bag),
each its own process, the plant waiting for all of them (``RigProcesses.start_rig``).
Throughput is measured from the plant's own log timestamps, from "all nodes matched: starting
time" to "duration 400 s reached", so process start-up and discovery are not counted (nor the
observers' drain after the plant's end, reported in the note). Second figure: the same loop
without the observers; third: with the recorder as a second node of the monitor's process
(``--observers-together``, this checkout only). utime+stime of each process is polled from
/proc every 0.2 s (CPU share over the running window). Each of ``--repeats`` repeats runs
with, together, then without the observers; medians are reported.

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

Live view (``--live``, this checkout only): each repeat adds two runs with observers and the
monitor's live view (``mpd-monitor --live``, as ``run_rig.sh --live``): one with no client
(the server alone) and one with a Foxglove client subscribed to every channel before time
starts (live_client.py, as Foxglove with the layout open; its CPU is counted apart), against
the runs with observers of the same repeats: the live view's cost. The figures that state the
targets are those of the runs without it.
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
    figure,
    issues_note,
    log,
    log_issues,
    log_time,
    median,
    next_domain,
    node_argv,
    parser,
    run_dir,
    run_on,
    run_window,
    serve_call,
    sides,
    wait_or_dump,
)

SCENARIO = "paper_integrated"
DURATION = 400.0  # s sim
PROFILE_DURATION = 100.0  # s sim
DT = 0.01  # s, plant sample period
NODES = ("estimator", "controller", "plant")
OBSERVERS = ("monitor", "recorder")
MAX_LAG = 2000  # steps: the plant's observer_max_lag (its default, set explicitly)
LAG_SLACK = 0.1  # s sim: observer reports are up to 100 steps old (ProgressReporter)
TARGET_STEPS, TARGET_RTF = 5000.0, 50.0
RUN_TIMEOUT = 300.0  # s wall
DRAIN_TIMEOUT = 60.0  # s wall for the monitor to finish after the plant
PROFILE_TXT = RESULTS / "lockstep_profile.txt"


def start_live(rig, client: bool) -> None:
    """Start the rig with observers as ``start_rig`` does, the monitor with its live view on
    a free port; with ``client``, live_client.py subscribed to every channel before the plant
    starts."""
    from mpd_rig.processes.launcher import executable, wait_until

    plan = dataclasses.replace(rig.run_plan("timeseries.csv", "bag"), live="127.0.0.1:0")
    *others, (plant, plant_args) = plan.plan()
    for node, arguments in others:
        rig.start(node.name, [executable(node.executable), *arguments])
    if client:
        wait_until(lambda: "live view on ws://" in rig.log("monitor"), 60.0,
                   "the monitor's live view")
        url = re.search(r"live view on (ws://\S+)", rig.log("monitor"))[1]
        rig.start("live_client", [sys.executable, str(BENCH / "live_client.py"), url,
                                  "--out", str(rig.workdir / "live_client.json")])
        wait_until(lambda: rig.log("monitor").count("subscribed to /mpd/live/") == 6, 60.0,
                   "the live client's subscriptions")
    rig.start(plant.name, [executable(plant.executable), *plant_args])


def start(rig, observers: bool, executor: str, profile: Path | None,
          together: bool = False, live: str = "") -> None:
    """Start the rig's processes, the plant last: as ``RigProcesses.start_rig`` does (with
    the recorder in the monitor's process if ``together``; with the monitor's live view,
    ``live`` "idle", and a client of it, "client"), or with the three nodes under st_node.py
    (``executor='single'``, no observers), or with every process under cProfile
    (``profile``: the folder of the profiles)."""
    if live:
        start_live(rig, live == "client")
        return
    if executor == "events" and profile is None:
        if observers:  # estimator, controller, monitor --csv, recorder, plant
            rig.start_rig(bag="bag", observers_together=together)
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
        rig.start("monitor", [*wrap, str(profile / "monitor"), "monitor", "--quiet", "--csv",
                              "timeseries.csv", *rig._observer_args()])
        rig.start("recorder", [*wrap, str(profile / "recorder"), "recorder", "bag", "--name",
                               "recorder", *rig._observer_args()])
    rig.start("plant", argv("plant"))


def one_run(tag: str, observers: bool, executor: str = "events", duration: float = DURATION,
            profile: bool = False, probe: bool = False, together: bool = False,
            live: str = "") -> dict:
    """One lock-step run: steps/s, RTF, CPU shares, holds for observers (also seen by
    hold_probe.py if ``probe``), log issues; ``together``: the recorder in the monitor's
    process (``mpd-monitor --bag``, its CPU counted as the monitor's); ``live``: the
    monitor's live view, "idle" (no client) or "client" (live_client.py, its CPU and the
    messages it took in the result)."""
    from mpd_rig.processes.launcher import RigProcesses

    waits = ("estimator", "controller", *(OBSERVERS if observers else ()))
    rig = RigProcesses(run_dir(tag), next_domain(), scenario=SCENARIO, wait_for=waits,
                       params={"plant": {"time_mode": "lockstep", "duration": duration,
                                         "observer_max_lag": MAX_LAG}})
    probe = probe and observers
    watched = ("monitor",) if together else OBSERVERS
    names = (*NODES, *(watched if observers else ()), *(("hold_probe",) if probe else ()),
             *(("live_client",) if live == "client" else ()))
    drain = None
    with rig:
        if probe:  # first, so that it has matched the plant's /clock when time starts
            rig.start("hold_probe", [sys.executable, str(BENCH / "hold_probe.py"), "--out",
                                     str(rig.workdir / "hold_probe.json")])
        if profile:
            (rig.workdir / "profile").mkdir()
        start(rig, observers, executor, rig.workdir / "profile" if profile else None, together,
              live)
        poller = CpuPoller(rig, names)
        check_exit(rig, "plant", poller.wait("plant", RUN_TIMEOUT))
        plant_end = time.monotonic()
        check_alive(rig, ("estimator", "controller"))
        if observers:
            code = wait_or_dump(rig, "monitor", DRAIN_TIMEOUT)
            if code is None:
                raise RuntimeError(f"monitor still running {DRAIN_TIMEOUT:g} s after the "
                                   f"plant's end; log tail:\n{rig.log('monitor')[-2000:]}")
            check_exit(rig, "monitor", code)
            drain = time.monotonic() - plant_end
            if not together:
                check_exit(rig, "recorder", rig.stop("recorder", signal.SIGTERM))
        if probe:
            check_exit(rig, "hold_probe", rig.stop("hold_probe", signal.SIGTERM))
        if live == "client":  # it ends when the monitor's server closes the connection
            check_exit(rig, "live_client", wait_or_dump(rig, "live_client", DRAIN_TIMEOUT))
        rig.stop_all()
        issues = log_issues(rig)
    plant_log = rig.log("plant")
    wall = run_window(plant_log)
    steps = int(round(duration / DT)) + 1  # samples 0..N, each integrated once
    shares, cpu_wall = poller.shares()
    wrote = re.search(r"wrote (\d+) samples", rig.log("monitor")) if observers else None
    held_log = re.search(r"held time for lagging observers: ([\d.]+) s", plant_log)
    r = {"wall": wall, "steps": steps, "steps_per_s": steps / wall, "rtf": steps * DT / wall,
         "cpu": shares, "cpu_wall": cpu_wall, "issues": issues, "other": poller.other_load(),
         "drain": drain, "monitor_samples": int(wrote[1]) if wrote else None,
         "held_logged": float(held_log[1]) if held_log else None,
         "dir": str(rig.workdir), "holds": None, "live_received": None}
    if live == "client":
        taken = json.loads((rig.workdir / "live_client.json").read_text())["received"]
        r["live_received"] = sum(n for topic, n in taken.items() if "alarms" not in topic)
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
    lines = [f"Lock-step rig with monitor and recorder, {PROFILE_DURATION:g} s sim of "
             f"{SCENARIO}, every process under cProfile (profile_node.py: CPU time of its main "
             "thread over its whole life, start-up included; blocked time does not count); "
             f"{r['steps_per_s']:.0f} steps/s under the profiler (not a throughput figure).",
             "Per process: the 5 functions with the most own CPU time. Full profiles: "
             f"{folder}/*.prof (pstats) and *.txt.", ""]
    first = {}
    for name in (*NODES, *OBSERVERS):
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


def monitor_ms(r: dict) -> float:
    """The monitor's CPU time per plant step of a run [ms]."""
    return 1e3 * r["cpu"]["monitor"] / r["steps_per_s"]


def live_figures(figs: Figures, obs: list[dict], idle: list[dict], client: list[dict],
                 sfx: str) -> None:
    """The live view's cost: its runs against those with observers of the same repeats."""
    rtf = median([r["rtf"] for r in obs])
    monitor = 100 * median([r["cpu"]["monitor"] for r in obs])
    per_step = median([monitor_ms(r) for r in obs])
    for kind, runs, what in (("live_idle", idle, "the monitor's live view with no client"),
                             ("live", client, "the monitor's live view and a Foxglove "
                              "client subscribed to every channel (live_client.py)")):
        if not runs:
            continue
        k_rtf = median([r["rtf"] for r in runs])
        note = (f"as lockstep.rtf with {what}; median of {len(runs)}: "
                + ", ".join(f"x{r['rtf']:.1f}" for r in runs)
                + f" against x{rtf:.1f} without it in the same repeats "
                f"({100 * (k_rtf / rtf - 1):+.0f} %); monitor CPU "
                f"{100 * median([r['cpu']['monitor'] for r in runs]):.0f} % core against "
                f"{monitor:.0f} %; CPU of the median run {cpu_text(middle(runs))}")
        if kind == "live":
            sent = [r["steps"] * 5 for r in runs]
            got = [r["live_received"] for r in runs]
            note += ("; sample messages the client took: "
                     + ", ".join(f"{g} of {n}" for g, n in zip(got, sent, strict=True)))
        lost = [r["monitor_samples"] for r in runs if r["monitor_samples"] != r["steps"]]
        note += (f"; MONITOR WROTE {lost} SAMPLES, not {runs[0]['steps']}" if lost else "")
        figure(figs, f"lockstep.{kind}.rtf{sfx}", k_rtf, "x",
               note + issues_note([i for r in runs for i in r["issues"]]))
        k_step = median([monitor_ms(r) for r in runs])
        figure(figs, f"cpu.lockstep.{kind}.monitor_per_step{sfx}", k_step, "ms",
               f"the monitor's CPU per plant step with {what} (CPU share / steps per s, "
               f"median of {len(runs)}), against {per_step:.3f} ms without it in the same "
               f"repeats: the live view's own cost, {1e3 * (k_step - per_step):+.0f} us per "
               "step, less subject to the machine's other load than the throughput")


def figures(obs: list[dict], bare: list[dict], single: list[dict], sfx: str,
            together: list[dict] = (), live_idle: list[dict] = (),
            live: list[dict] = ()) -> Figures:
    """The figures of one side's runs (names suffixed ``sfx``)."""
    figs: Figures = {}
    steps = median([r["steps_per_s"] for r in obs])
    rtf = median([r["rtf"] for r in obs])
    verdict = "met" if steps >= TARGET_STEPS and rtf >= TARGET_RTF else "TARGET MISSED"
    lost = [r["monitor_samples"] for r in obs if r["monitor_samples"] != r["steps"]]
    figure(figs, f"lockstep.steps_per_s{sfx}", steps, "steps/s",
           f"median of {len(obs)}: {each(obs)}; 100 Hz plant, 20 Hz control, with monitor "
           f"(--csv) and recorder; target >= {TARGET_STEPS:g}: {verdict}; monitor done "
           f"{median([r['drain'] for r in obs]):.1f} s after the plant; other load "
           f"{median([r['other'] for r in obs]):.2f} cores"
           + (f"; MONITOR WROTE {lost} SAMPLES, not {obs[0]['steps']}" if lost else "")
           + issues_note([i for r in obs for i in r["issues"]]))
    figure(figs, f"lockstep.rtf{sfx}", rtf, "x",
           f"sim s per wall s ({DURATION:g} s sim / wall from 'starting time' to 'duration "
           f"... reached'), with observers; target >= {TARGET_RTF:g}x: {verdict}")
    figure(figs, f"lockstep.wall_{DURATION:g}s{sfx}", median([r["wall"] for r in obs]), "s",
           "median wall time of the run with observers (start-up and discovery excluded)")
    value, note = held(obs)
    figure(figs, f"lockstep.observer_hold{sfx}", value, "s", note)
    for node in (*NODES, *OBSERVERS):
        vals = [r["cpu"][node] for r in obs]
        figure(figs, f"cpu.lockstep.{node}{sfx}", 100 * median(vals), "% core",
               f"utime+stime / wall over the running window (~{obs[0]['cpu_wall']:.0f} s); "
               f"median of the {len(obs)} runs with observers: "
               + ", ".join(f"{100 * v:.0f}" for v in vals))
    total = sum(100 * median([r["cpu"][x] for r in obs]) for x in (*NODES, *OBSERVERS))
    figure(figs, f"cpu.lockstep.total{sfx}", total, "% core",
           "sum of the five processes above (of 200 % on this 2-core machine)")

    if together:
        t_rtf = median([r["rtf"] for r in together])
        lost = [r["monitor_samples"] for r in together if r["monitor_samples"] != r["steps"]]
        figure(figs, f"lockstep.observers_together.rtf{sfx}", t_rtf, "x",
               f"as lockstep.rtf, the recorder a second node of the monitor's process "
               f"(run_rig.sh --observers-together); median of {len(together)}: "
               + ", ".join(f"x{r['rtf']:.1f}" for r in together)
               + f" against x{rtf:.1f} in two processes in the same runs; CPU of the median "
               f"run {cpu_text(middle(together))}; target >= {TARGET_RTF:g}x: "
               + ("met" if t_rtf >= TARGET_RTF else "TARGET MISSED")
               + (f"; MONITOR WROTE {lost} SAMPLES, not {together[0]['steps']}" if lost else "")
               + issues_note([i for r in together for i in r["issues"]]))
    live_figures(figs, obs, live_idle, live, sfx)
    b_steps = median([r["steps_per_s"] for r in bare])
    figure(figs, f"lockstep.no_observers.steps_per_s{sfx}", b_steps, "steps/s",
           f"the same loop without monitor and recorder; median of {len(bare)}: "
           f"{each(bare)}; x{median([r['rtf'] for r in bare]):.1f}; CPU of the median run "
           f"{cpu_text(middle(bare))}; other load {median([r['other'] for r in bare]):.2f} "
           "cores" + issues_note([i for r in bare for i in r["issues"]]))
    if single:
        s_steps = median([r["steps_per_s"] for r in single])
        figure(figs, f"lockstep.no_observers.single_threaded.steps_per_s{sfx}", s_steps,
               "steps/s", f"without observers, SingleThreadedExecutor in all three nodes "
               f"(st_node.py); median of {len(single)}: {each(single)}; "
               f"{s_steps / b_steps:.2f}x the EventsExecutor figure; CPU of the median run "
               f"{cpu_text(middle(single))}"
               + issues_note([i for r in single for i in r["issues"]]))
    return figs


def measure(repeats: int = 3, compare: bool = False, baseline: Path | None = None,
            profile: bool = True, probe: bool = False, live: bool = False) -> Figures:
    runs = {s: {"obs": [], "bare": [], "single": [], "together": [], "live_idle": [],
                "live": []} for s in sides(baseline)}
    variants = [("obs", True, "events"), ("together", True, "events"),
                ("bare", False, "events")]
    if compare:
        variants.append(("single", False, "single"))
    if live:
        variants += [("live_idle", True, "events"), ("live", True, "events")]
    options = {"together": {"together": True}, "live_idle": {"live": "idle"},
               "live": {"live": "client"}}
    for i in range(repeats):
        for kind, observers, executor in variants:
            for side in runs:
                if kind in options and side.root is not None:
                    continue  # an option of this checkout (a baseline may not have it)
                extra = options.get(kind, {})
                r = run_on(side, one_run, tag=f"lockstep_{kind}_{i + 1}{side.suffix}",
                           observers=observers, executor=executor, probe=probe, **extra)
                held = (f"; held {r['held_logged']:.2f} s (plant's log)"
                        if r["held_logged"] is not None else "")
                if r["holds"]:
                    held += (f"; hold_probe: held {r['holds']['held_s']:.2f} s in "
                             f"{r['holds']['held_n']}")
                log(f"lock-step {kind} ({side.label}) run {i + 1}/{repeats}: {r['wall']:.2f} "
                    f"s wall, {r['steps_per_s']:.0f} steps/s, x{r['rtf']:.1f}, CPU "
                    f"{cpu_text(r)}; other load {r['other']:.2f} cores{held}")
                runs[side][kind].append(r)
    figs: Figures = {}
    for side, by_kind in runs.items():
        figs.update(figures(by_kind["obs"], by_kind["bare"], by_kind["single"], side.suffix,
                            by_kind["together"], by_kind["live_idle"], by_kind["live"]))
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
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--compare-executors", action="store_true",
                   help="also run without observers under SingleThreadedExecutor")
    p.add_argument("--no-profile", action="store_true", help="skip the profiled run")
    p.add_argument("--hold-probe", action="store_true",
                   help="also measure the holds for observers from outside (hold_probe.py)")
    p.add_argument("--live", action="store_true", help="also run with the monitor's live "
                   "view, without and with a client (its cost)")
    args = p.parse_args()
    if args.call:
        return serve_call(args, globals())
    emit(measure(args.repeats, args.compare_executors, args.baseline, not args.no_profile,
                 args.hold_probe, args.live), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
