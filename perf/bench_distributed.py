"""Figures: what the distributed plant costs, A/B against the Kaasa plant in one run.

Three figures per model (``kaasa``; ``distributed`` with ``--segments`` cells per path, 20 by
default), the two measured alternately, best of ``--repeats``:

* offline: :func:`mpd_rig.offline.simulation.simulate` of the 100 s ``paper_integrated``
  scenario, its real-time factor (target for the distributed plant ≥ 100x);
* Monte Carlo: :func:`mpd_rig.montecarlo.study.run_batch` of the same scenario on ``--runs`` plants
  (seed 1) with L1 and with PI, runs per second (target: at least a third of the Kaasa
  plant's);
* plant CPU per 50 ms control period: ``PlantRuntime.begin_step`` + ``end_step`` five times
  (the plant core's work per frame of the ROS plant node, without its messages; target
  ≤ 0.3 ms).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import sys
import time

from benchlib import emit, figure, log, parser

SCENARIO = "paper_integrated"
RTF_TARGET = 100.0
MC_TARGET = 1.0 / 3.0
PERIOD_TARGET_MS = 0.3
STEPS_PER_PERIOD = 5  #: 50 ms control period at the plant's 10 ms


def _settings(model: str, segments: int) -> dict:
    return {"plant": {"model": model, "segments": segments}}


def offline(model: str, segments: int) -> float:
    """Wall seconds of one offline run."""
    from mpd_rig.offline.simulation import simulate
    from mpd_rig.scenarios import get_scenario

    scenario = get_scenario(SCENARIO)
    t0 = time.perf_counter()
    simulate(scenario, _settings(model, segments))
    return time.perf_counter() - t0


def montecarlo(model: str, segments: int, runs: int, duration: float) -> float:
    """Wall seconds of one batch of ``runs`` plants with L1 and one with PI."""
    from mpd_rig.montecarlo.study import draw_plants, run_batch
    from mpd_rig.scenarios import get_scenario

    scenario = dataclasses.replace(get_scenario(SCENARIO), duration=duration)
    plants = draw_plants(runs, seed=1)
    t0 = time.perf_counter()
    for controller in ("l1", "pi"):
        run_batch(scenario, plants, controller, _settings(model, segments))
    return time.perf_counter() - t0


def plant_period(model: str, segments: int, periods: int = 2000) -> float:
    """Seconds of plant core work per control period (begin_step + end_step, 5 times)."""
    from mpd_plant_sim.runtime import PlantRuntime
    from mpd_rig.scenarios import config_parameters

    rt = PlantRuntime({**config_parameters("plant"), "model": model, "segments": segments})
    rt.command(0.36)
    t0 = time.perf_counter()
    for _ in range(periods * STEPS_PER_PERIOD):
        rt.begin_step()
        rt.end_step()
    return (time.perf_counter() - t0) / periods


def measure(segments: int, repeats: int, runs: int, duration: float) -> dict:
    figs: dict = {}
    models = ("kaasa", "distributed")
    walls: dict[str, dict[str, list[float]]] = {m: {"offline": [], "mc": [], "period": []}
                                               for m in models}
    offline("kaasa", segments)  # warm-up: imports, first-call caches
    for r in range(repeats):  # alternated, so that both share the machine's conditions
        for m in models:
            log(f"distributed bench: round {r + 1}/{repeats}, {m} ...")
            walls[m]["offline"].append(offline(m, segments))
            walls[m]["mc"].append(montecarlo(m, segments, runs, duration))
            walls[m]["period"].append(plant_period(m, segments))
    load = os.getloadavg()[0]
    best = {m: {k: min(v) for k, v in w.items()} for m, w in walls.items()}
    label = {"kaasa": "kaasa", "distributed": f"distributed N = {segments}"}
    for m in models:
        rtf = 100.0 / best[m]["offline"]
        note = f"{label[m]}: 100 s {SCENARIO} offline, best of {repeats}"
        if m == "distributed":
            note += (f"; target ≥ {RTF_TARGET:g}x: "
                     f"{'target met' if rtf >= RTF_TARGET else 'TARGET MISSED'}")
        figure(figs, f"distributed.offline_rtf.{m}", rtf, "x", note)
    for m in models:
        rate = 2 * runs / best[m]["mc"]
        figure(figs, f"distributed.montecarlo_runs_per_second.{m}", rate, "runs/s",
               f"{label[m]}: {runs} plants x (L1, PI), {duration:g} s {SCENARIO}, one batch "
               f"per controller, best of {repeats}")
    share = best["kaasa"]["mc"] / best["distributed"]["mc"]
    figure(figs, "distributed.montecarlo_share_of_kaasa", share, "",
           f"distributed runs/s over kaasa runs/s; target ≥ 1/3: "
           f"{'target met' if share >= MC_TARGET else 'TARGET MISSED'}")
    for m in models:
        ms = best[m]["period"] * 1e3
        note = (f"{label[m]}: PlantRuntime begin_step + end_step x {STEPS_PER_PERIOD} per 50 ms "
                f"control period, best of {repeats} x 2000 periods")
        if m == "distributed":
            note += (f"; target ≤ {PERIOD_TARGET_MS} ms: "
                     f"{'target met' if ms <= PERIOD_TARGET_MS else 'TARGET MISSED'}")
        figure(figs, f"distributed.plant_cpu_per_period.{m}", ms, "ms", note)
    figure(figs, "distributed.load_average", load, "",
           f"1-minute load average at the end, on {os.cpu_count()} cores")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--segments", type=int, default=20, help="cells per flow path (20)")
    p.add_argument("--repeats", type=int, default=3, help="rounds, alternated; best counts (3)")
    p.add_argument("--runs", type=int, default=1000, help="Monte Carlo plants (1000)")
    p.add_argument("--duration", type=float, default=100.0,
                   help="Monte Carlo scenario duration (100 s)")
    args = p.parse_args()
    figs = measure(args.segments, args.repeats, args.runs, args.duration)
    emit(figs, None)
    if args.json is not None:  # the figures with where they come from beside them
        from mpd_rig.provenance import provenance

        meta = {**provenance(), "command": shlex.join(["python", *sys.argv])}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"meta": meta, **figs}, indent=2) + "\n",
                             encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
