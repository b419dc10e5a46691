"""Figure 3: the highest free-running time_scale at which the rig still matches offline.

For each scale, paper_integrated (100 s, 100 Hz plant, 20 Hz controller) runs free-running
and recorded (``RigProcesses.start_rig(bag="bag")``: the run's observer records the bag and
writes timeseries.csv, one row per plant sample; on code from before the one observer, a
baseline, the monitor and the recorder); its p_bit is compared sample by sample (matched by
sim time) with the offline ``simulate`` of the same installed code. A run passes when every
one of the 10001 samples is present and within 0.5 bar; a scale passes when each of its
``--repeats`` runs (default 2; a failed run ends the repeats) passes, because one run is not
enough on a shared machine (x10 gave anything from 0.03 to 3.9 bar). Every scale is tried
(default 10, 20, 30, 40, 50, 60, 80; on a loaded machine a higher one can pass where a lower
one failed, which the note says). Also reported per scale: the real-time factor achieved
(100.01 s over the plant's logged wall window), lost samples, and whether the plant logged
"cannot keep time_scale".
A/B (``--baseline DIR``): each run is also made on the baseline's rig (this script's
``one_scale`` under DIR's python, benchlib.run_on), alternating this, baseline; figures
``NAME.baseline``. ``--load N`` runs N busy loops (one core each) beside every run, on both
sides: the rig on a loaded machine, as beside the test suite.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
from benchlib import (
    BusyLoad,
    CpuPoller,
    check_alive,
    check_exit,
    emit,
    end_observers,
    figure,
    issues_note,
    log,
    log_issues,
    next_domain,
    parser,
    recorded_observers,
    run_dir,
    run_on,
    run_window,
    serve_call,
    sides,
)

SCENARIO = "paper_integrated"
TOLERANCE = 0.5  # bar
TARGET = 50.0
SCALES = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0)
DT = 0.01  # s, plant sample period


@functools.cache
def offline_p_bit() -> np.ndarray:
    """p_bit [bar] of the offline simulation, one per plant sample."""
    from mpd_rig.offline.simulation import simulate
    from mpd_rig.scenarios import get_scenario

    return simulate(get_scenario(SCENARIO)).data["p_bit"]


def one_scale(scale: float, run: int, suffix: str = "") -> dict:
    """One free-running run at ``scale``: its deviation from offline and what went wrong."""
    from mpd_rig.processes.launcher import RigProcesses
    from mpd_rig.scenarios import get_scenario
    from mpd_rig.timeseries import read_csv

    offline = offline_p_bit()
    duration = float(get_scenario(SCENARIO).duration)
    rig = RigProcesses(run_dir(f"free_x{scale:g}_{run}{suffix}"), next_domain(),
                       scenario=SCENARIO,
                       params={"plant": {"time_mode": "free", "time_scale": scale,
                                         "duration": duration}})
    observers = recorded_observers(rig)
    rig.wait_for = ",".join(("estimator", "controller", *observers))
    writer = observers[0]  # the observer that writes the time series
    with rig:
        rig.start_rig(bag="bag")
        poller = CpuPoller(rig, ("estimator", "controller", *observers, "plant"))
        check_exit(rig, "plant", poller.wait("plant", 3 * duration / scale + 120.0))
        hung = end_observers(rig, 30.0) is None
        check_alive(rig, ("estimator", "controller"))
        if hung and "wrote" not in rig.log(writer):
            raise RuntimeError(f"{writer} hung without writing its CSV; log tail:\n"
                               + rig.log(writer)[-2000:])
        rig.stop_all()
        plant_log = rig.log("plant")
        issues = log_issues(rig)
    wall = run_window(plant_log)
    ros = read_csv(rig.workdir / "timeseries.csv")
    idx = np.rint(ros["t"] / DT).astype(int)
    ok = (idx >= 0) & (idx < len(offline)) & np.isfinite(ros["p_bit"])
    dev = np.full(len(offline), np.nan)
    dev[idx[ok]] = np.abs(ros["p_bit"][ok] - offline[idx[ok]])
    lost = int(np.isnan(dev).sum())
    max_dev = float(np.nanmax(dev)) if lost < len(dev) else math.nan
    worst_t = float(np.nanargmax(dev) * DT) if lost < len(dev) else math.nan
    # gaps in the columns the loop itself produces (lost estimates or commands)
    gaps = {c: int(np.isnan(ros[c]).sum()) for c in ("p_bit_est", "u_c")}
    # a loop that starts late: no estimate or command for the first samples
    first = {c: float(ros["t"][np.argmax(np.isfinite(ros[c]))]) if np.isfinite(ros[c]).any()
             else math.nan for c in ("p_bit_est", "u_c")}
    return {"scale": scale, "run": run, "first": first, "dir": rig.workdir.name,
            "samples": len(offline), "max_dev": max_dev, "worst_t": worst_t, "lost": lost,
            "rows": len(ros["t"]), "rtf": len(offline) * DT / wall, "gaps": gaps,
            "cannot_keep": "cannot keep time_scale" in plant_log, "issues": issues,
            "writer": writer, "writer_hung": hung, "cpu": poller.shares()[0],
            "other": poller.other_load(),
            "passed": lost == 0 and max_dev <= TOLERANCE}


def run_notes(r: dict) -> list[str]:
    cpu = ", ".join(f"{n} {100 * v:.0f}%" for n, v in r["cpu"].items())
    notes = [f"worst at t = {r['worst_t']:.2f} s", f"achieved x{r['rtf']:.1f}",
             f"CPU {cpu}, other load {r['other']:.2f} cores"]
    late = {c: t for c, t in r["first"].items() if t != 0.0}  # NaN: never
    if late:
        notes.append("LATE START: first " + ", ".join(f"{c} at t = {t:.2f} s"
                                                       for c, t in late.items()))
    if r["lost"]:
        notes.append(f"LOST {r['lost']} of {r['samples']} samples ({r['rows']} rows)")
    if any(r["gaps"].values()):
        notes.append("GAPS " + ", ".join(f"{c} {n}" for c, n in r["gaps"].items() if n))
    if r["writer_hung"]:
        notes.append(f"{r['writer'].upper()} HUNG after writing its CSV (killed; gdb stacks "
                     f"in results/runs/{r['dir']}/{r['writer']}_hang_gdb.txt)")
    if r["cannot_keep"]:
        notes.append("plant logged 'cannot keep time_scale'")
    return notes


def figures(per_scale: list[tuple[float, list[dict]]], repeats: int, sfx: str,
            load: int = 0) -> dict:
    """The figures of one side's runs per scale (names suffixed ``sfx``)."""
    figs: dict = {}
    passed = {scale: all(r["passed"] for r in runs) for scale, runs in per_scale}
    passing = [scale for scale, ok in passed.items() if ok]
    best = max(passing) if passing else None
    nonmono = best is not None and any(not ok and scale < best for scale, ok in passed.items())
    met = best is not None and best >= TARGET
    tried = ", ".join(f"x{scale:g} {'pass' if passed[scale] else 'fail'}"
                      for scale, _ in per_scale)
    figure(figs, f"free.highest_passing_scale{sfx}", best, "x",
           f"p_bit within {TOLERANCE} bar of offline at every sample, no sample lost, in each "
           f"of {repeats} runs, recorded (bag and CSV)"
           + (f", {load} busy loop(s) beside each run" if load else "")
           + f"; tried {tried}; target >= {TARGET:g}x: "
           + ("met" if met else "TARGET MISSED")
           + ("; NOT MONOTONIC: a lower scale failed" if nonmono else ""))
    for scale, runs in per_scale:
        worst = max(runs, key=lambda r: r["max_dev"] if math.isfinite(r["max_dev"]) else 1e9)
        each = ", ".join(f"{r['max_dev']:.3f}" for r in runs)
        notes = [f"max over {len(runs)} run(s): {each} bar", *run_notes(worst),
                 "pass" if passed[scale] else "FAIL"]
        figure(figs, f"free.max_dev_p_bit.x{scale:g}{sfx}", worst["max_dev"], "bar",
               "; ".join(notes) + issues_note(
                   [i for r in runs for i in r["issues"] if "cannot keep time_scale" not in i]))
    return figs


def measure(scales: tuple[float, ...] = SCALES, repeats: int = 2,
            baseline: Path | None = None, load: int = 0) -> dict:
    """Each scale up to ``repeats`` times per side, with ``load`` busy loops beside each run;
    a scale passes only if every run passes (a failed run ends that scale's repeats)."""
    both = sides(baseline)
    per_scale: dict = {side: [] for side in both}
    for scale in scales:
        runs: dict = {side: [] for side in both}
        for i in range(repeats):
            for side in both:
                if runs[side] and not runs[side][-1]["passed"]:
                    continue
                log(f"free-running x{scale:g} ({side.label}) run {i + 1}: "
                    f"~{100.0 / scale + 6:.0f} s ...")
                with BusyLoad(load):
                    r = run_on(side, one_scale, scale=scale, run=i + 1, suffix=side.suffix)
                log(f"free-running x{scale:g} ({side.label}) run {i + 1}: max |dp_bit| "
                    f"{r['max_dev']:.3f} bar at t = {r['worst_t']:.2f} s, lost {r['lost']}, "
                    f"achieved x{r['rtf']:.1f}, {'pass' if r['passed'] else 'FAIL'}")
                runs[side].append(r)
        for side in both:
            per_scale[side].append((scale, runs[side]))
    figs: dict = {}
    for side in both:
        figs.update(figures(per_scale[side], repeats, side.suffix, load))
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0], baseline=True)
    p.add_argument("--scales", type=lambda s: tuple(float(x) for x in s.split(",")),
                   default=SCALES, help="comma-separated, increasing, e.g. 10,20,50")
    p.add_argument("--repeats", type=int, default=2, help="runs per scale (until one fails)")
    p.add_argument("--load", type=int, default=0,
                   help="busy loops (one core each) beside every run, on both sides")
    args = p.parse_args()
    if args.call:
        return serve_call(args, globals())
    emit(measure(args.scales, args.repeats, args.baseline, args.load), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
