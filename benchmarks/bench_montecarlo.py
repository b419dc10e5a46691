"""Figure: Monte Carlo runs per second. One batch of N random plants through the offline rig.

Times :func:`mpd_rig.montecarlo.run_batch` of the 100 s ``paper_integrated`` scenario with the
L1 controller and with the PI baseline on the same N plants (seed 1); a run is one plant
with one controller. Target: 1000 runs of 100 s in under a minute on 2 cores.
"""

from __future__ import annotations

import time

from benchlib import emit, figure, log, parser

SCENARIO = "paper_integrated"
TARGET_S = 60.0


def measure(runs: int = 1000) -> dict:
    from mpd_rig.montecarlo import draw_plants, run_batch
    from mpd_rig.scenarios import get_scenario

    scenario = get_scenario(SCENARIO)
    plants = draw_plants(runs, seed=1)
    figs: dict = {}
    walls = {}
    for controller in ("l1", "pi"):
        log(f"montecarlo: {runs} plants, {controller} ...")
        t0 = time.perf_counter()
        run_batch(scenario, plants, controller)
        walls[controller] = time.perf_counter() - t0
    total = sum(walls.values())
    per_1000 = total / (2 * runs) * 1000.0
    verdict = "target met" if per_1000 < TARGET_S else "TARGET MISSED"
    figure(figs, "montecarlo.runs_per_second", 2 * runs / total, "runs/s",
           f"{runs} plants x (L1, PI), {scenario.duration:g} s {SCENARIO} each, one batch per "
           f"controller: L1 {walls['l1']:.1f} s, PI {walls['pi']:.1f} s; 1000 runs take "
           f"{per_1000:.1f} s (target < {TARGET_S:g} s: {verdict})")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000)
    args = p.parse_args()
    emit(measure(args.runs), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
