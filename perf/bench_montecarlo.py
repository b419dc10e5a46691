"""Figures: Monte Carlo runs per second, one batch and a chunked study in process and on Dask.

One batch: :func:`mpd_rig.montecarlo.study.run_batch` of the 100 s ``paper_integrated`` scenario
with the L1 controller and with the PI baseline on the same N plants (seed 1), and of the same
scenario at a study's run length (:data:`mpd_rig.montecarlo.study.DURATION`, 300 s); a run is one
plant with one controller. Target: 1000 runs of 100 s in under a minute on 2 cores. The
linearised loops of a study (:func:`mpd_rig.montecarlo.study.linear_metrics`, poles and S_max per
plant and controller) on ``--linear-runs`` plants: plants per second.

Study: the same scenario over ``--study-runs`` plants (4000: 4 chunks of 1000) as
``mpd-montecarlo`` runs it (``mpd_rig.montecarlo.workers.Study`` with its default settings: 300 s
runs and the linearised loops, chunk files in a temporary folder), in process and on a
LocalCluster of 1 and 2 worker processes. The runs/s on workers
count from the first submitted chunk to the last result (the workers' imports included); the
cluster's start is a figure of its own. The modes alternate for ``--rounds`` rounds, a fresh
cluster each time, and the best of each counts. The Dask overhead is 1 worker against in
process, target < 10 %.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from benchlib import emit, figure, log, parser

SCENARIO = "paper_integrated"
TARGET_S = 60.0
OVERHEAD_TARGET = 10.0  #: % of 1 Dask worker against in process
WORKERS = (1, 2)


def measure(runs: int = 1000) -> dict:
    import dataclasses

    from mpd_rig.montecarlo.study import DURATION, draw_plants, run_batch
    from mpd_rig.scenarios import get_scenario

    figs: dict = {}
    plants = draw_plants(runs, seed=1)
    for name, duration in (("", None), (".study_duration", DURATION)):
        scenario = get_scenario(SCENARIO)
        if duration is not None:
            scenario = dataclasses.replace(scenario, duration=duration)
        walls = _per_controller(f"{runs} plants, {scenario.duration:g} s",
                                lambda c, sc=scenario: run_batch(sc, plants, c))
        total = sum(walls.values())
        per_1000 = total / (2 * runs) * 1000.0
        verdict = ("" if duration is not None else
                   f" (target < {TARGET_S:g} s: "
                   f"{'target met' if per_1000 < TARGET_S else 'TARGET MISSED'})")
        figure(figs, f"montecarlo{name}.runs_per_second", 2 * runs / total, "runs/s",
               f"{runs} plants x (L1, PI), {scenario.duration:g} s {SCENARIO} each, one batch "
               f"per controller: L1 {walls['l1']:.1f} s, PI {walls['pi']:.1f} s; 1000 runs "
               f"take {per_1000:.1f} s{verdict}")
    return figs


def _per_controller(what: str, call) -> dict[str, float]:
    """Wall time (s) of call(controller) for the L1 and the PI, each logged as it starts."""
    walls = {}
    for controller in ("l1", "pi"):
        log(f"montecarlo: {what}, {controller} ...")
        t0 = time.perf_counter()
        call(controller)
        walls[controller] = time.perf_counter() - t0
    return walls


def measure_linear(runs: int) -> dict:
    from mpd_rig.montecarlo.study import draw_plants, linear_metrics
    from mpd_rig.scenarios import get_scenario

    scenario = get_scenario(SCENARIO)
    plants = draw_plants(runs, seed=1)
    figs: dict = {}
    walls = _per_controller(f"linearised loops of {runs} plants",
                            lambda c: linear_metrics(scenario, plants, c))
    total = sum(walls.values())
    figure(figs, "montecarlo.linear.plants_per_second", 2 * runs / total, "loops/s",
           f"{runs} plants x (L1, PI): poles and S_max on 2000 frequencies of each linearised "
           f"loop: L1 {walls['l1']:.1f} s, PI {walls['pi']:.1f} s; 1000 plants x 2 take "
           f"{total / runs * 1000.0:.1f} s")
    return figs


def measure_study(runs: int, rounds: int) -> dict:
    from mpd_rig.montecarlo.study import chunk_sizes
    from mpd_rig.montecarlo.workers import InProcess, Study, open_workers
    from mpd_rig.scenarios import get_scenario

    scenario = get_scenario(SCENARIO)
    chunks = len(chunk_sizes(runs))
    figs: dict = {}
    walls: dict[str, list[float]] = {"in_process": [], **{f"workers_{n}": [] for n in WORKERS}}
    starts: dict[int, list[float]] = {n: [] for n in WORKERS}
    with tempfile.TemporaryDirectory() as tmp:
        def timed(name: str, workers) -> None:
            log(f"montecarlo study: {runs} plants ({chunks} chunks) {workers.description} ...")
            t0 = time.perf_counter()
            Study(scenario, runs, 1, Path(tmp) / f"{name}_{len(walls[name])}").run(workers)
            walls[name].append(time.perf_counter() - t0)

        for _ in range(rounds):  # alternated, so that all share the machine's conditions
            timed("in_process", InProcess())
            for n in WORKERS:
                t0 = time.perf_counter()
                with open_workers(workers=n) as workers:
                    starts[n].append(time.perf_counter() - t0)
                    timed(f"workers_{n}", workers)
    load = os.getloadavg()[0]
    best = {name: min(w) for name, w in walls.items()}
    for n in WORKERS:
        figure(figs, f"montecarlo.study.workers_{n}.cluster_start", min(starts[n]), "s",
               f"LocalCluster of {n} worker process{'es' if n > 1 else ''} up (best of "
               f"{rounds})")
    for name, wall in best.items():
        speedup = "" if name == "in_process" else f", x{best['in_process'] / wall:.2f} of in " \
                                                   "process"
        figure(figs, f"montecarlo.study.{name}.runs_per_second", 2 * runs / wall, "runs/s",
               f"{runs} plants x (L1, PI), {chunks} chunk{'s' if chunks > 1 else ''}, "
               f"{name.replace('_', ' ')}: best of "
               f"{' / '.join(f'{w:.1f}' for w in walls[name])} s{speedup} (load average "
               f"{load:.1f} on {os.cpu_count()} cores)")
    overhead = 100.0 * (best["workers_1"] / best["in_process"] - 1.0)
    started = 100.0 * ((best["workers_1"] + min(starts[1])) / best["in_process"] - 1.0)
    verdict = "target met" if overhead < OVERHEAD_TARGET else "TARGET MISSED"
    figure(figs, "montecarlo.study.dask_overhead", overhead, "%",
           f"1 Dask worker process against in process on the same {chunks} "
           f"chunk{'s' if chunks > 1 else ''}, best of {rounds} each (target < "
           f"{OVERHEAD_TARGET:g} %: {verdict}); {started:.1f} % with the cluster's start")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000, help="plants of the one batch (1000)")
    p.add_argument("--linear-runs", type=int, default=200,
                   help="plants of the linearised loops' figure (200)")
    p.add_argument("--study-runs", type=int, default=4000,
                   help="plants of the study in process and on workers (4000)")
    p.add_argument("--rounds", type=int, default=3,
                   help="studies per mode, alternated; the best counts (3)")
    args = p.parse_args()
    emit(measure(args.runs) | measure_linear(args.linear_runs)
         | measure_study(args.study_runs, args.rounds), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
