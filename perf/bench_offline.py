"""Figure 1: the offline core (no ROS). Wall time of the 100 s paper_integrated scenario.

Times :func:`mpd_rig.offline.simulation.simulate` (plant + estimator + controller in one process,
the rig's step order), best of N and median, and its real-time factor; as references, the cost
per step of the plant runtime alone and of the whole offline step.
"""

from __future__ import annotations

import time

from benchlib import emit, figure, log, machine_busy_seconds, median, parser

SCENARIO = "paper_integrated"
TARGET_S = 0.2


def time_simulate(repeats: int) -> tuple[list[float], list[float], int, float, float]:
    """Wall and CPU (process) seconds of each run, samples, sim duration, other load."""
    from mpd_rig.offline.simulation import simulate
    from mpd_rig.scenarios import get_scenario

    scenario = get_scenario(SCENARIO)  # loading and validating the YAML is not timed
    simulate(scenario)  # warm-up: imports, first-call caches
    times, cpu = [], []
    n = 0
    busy0, own0, wall0 = machine_busy_seconds(), time.process_time(), time.perf_counter()
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        result = simulate(scenario)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        n = len(result["t"])
    wall = time.perf_counter() - wall0
    other = (machine_busy_seconds() - busy0 - (time.process_time() - own0)) / wall
    return times, cpu, n, float(scenario.duration), max(0.0, other)


def time_plant(repeats: int, steps: int) -> list[float]:
    """Seconds per step of PlantRuntime.begin_step + end_step (config parameters, no events)."""
    from mpd_plant_sim.runtime import PlantRuntime
    from mpd_rig.scenarios import config_parameters

    params = config_parameters("plant")
    per_step = []
    for _ in range(repeats + 1):  # the first is a warm-up
        rt = PlantRuntime(params)
        t0 = time.perf_counter()
        for _ in range(steps):
            rt.begin_step()
            rt.end_step()
        per_step.append((time.perf_counter() - t0) / steps)
    return per_step[1:]


def measure(repeats: int = 5) -> dict:
    figs: dict = {}
    log(f"offline: simulate({SCENARIO}) x {repeats} ...")
    times, cpu, n, duration, other = time_simulate(repeats)
    best, med = min(times), median(times)
    verdict = "target met" if best < TARGET_S else "TARGET MISSED"
    figure(figs, "offline.paper_integrated.wall_best", best, "s",
           f"best of {repeats}, {n} samples of {duration:g} s sim; target < {TARGET_S} s: "
           f"{verdict}; other load on the machine meanwhile {other:.2f} cores")
    figure(figs, "offline.paper_integrated.wall_median", med, "s",
           f"median of {repeats} (all: {', '.join(f'{t:.3f}' for t in times)})")
    figure(figs, "offline.paper_integrated.cpu_best", min(cpu), "s",
           "process CPU time of the best run (less sensitive to other load than wall time; "
           f"all: {', '.join(f'{t:.3f}' for t in cpu)})")
    figure(figs, "offline.paper_integrated.rtf", duration / best, "x",
           "sim seconds per wall second, from the best run")
    figure(figs, "offline.step_cost", best / n * 1e6, "us/step",
           "whole offline step (plant + estimator + controller + row), best run")
    log("offline: plant-only steps ...")
    plant = time_plant(repeats, n)
    figure(figs, "offline.plant_step_cost", min(plant) * 1e6, "us/step",
           f"PlantRuntime.begin_step + end_step (RK4, 1 substep), best of {repeats} x {n}; "
           f"median {median(plant) * 1e6:.1f} us")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    emit(measure(args.repeats), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
