"""The seven tests of the MPD choke-control benchmark (BENCHMARK_NOTES.md) as the rig runs them,
and their scores, for any controller: one table of tests, the KPIs each test reports, and the
side-by-side report of several controllers.

Pure numpy (no rclpy). The set-point is in p_bit, as everywhere in the rig. Every KPI comes
from :mod:`mpd_rig.analysis.kpi` (one definition in the project): step tests report the benchmark's
rise time (to 90 % of the step), settling time (±5 % of the step) and overshoot per step;
disturbance tests (T2-T5) RMSE, maximum signed error, IAE and ISE of e = p_bit − r; T5 adds the
trapped error at 100 + 4 t_r and the largest error after the restart; every test the choke
effort IAW = ∫|dz_c/dt| dt and IAA = ∫|d²z_c/dt²| dt of the measured opening. T6/T7 are the
stability margins identified from the run (:mod:`mpd_rig.analysis.margins`), each controller marked
pass or fail against the margin criteria (:data:`mpd_rig.analysis.margins.CRITERIA`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from mpd_common.scenario import Scenario

from .kpi import compute_kpis
from .margins import CRITERIA, Margins

STEPS, DISTURBANCE, MARGINS = "steps", "disturbance", "margins"


@dataclass(frozen=True)
class BenchTest:
    """One benchmark test: its code, the scenario that runs it and what it scores."""

    code: str  #: T1 ... T7
    scenario: str  #: shipped scenario name
    kind: str  #: steps, disturbance or margins
    title: str
    t_trap: float | None = None  #: T5: time of the trapped error, 100 + 4 t_r (s)


TESTS = (
    BenchTest("T1", "setpoint_steps", STEPS, "pressure steps"),
    BenchTest("T2", "downlinking", DISTURBANCE, "downlinking"),
    BenchTest("T3", "flow_ramps", DISTURBANCE, "flow ramps"),
    BenchTest("T4", "connection", DISTURBANCE, "connection"),
    BenchTest("T5", "pump_shutdown", DISTURBANCE, "pump shutdown and recovery", t_trap=220.0),
    BenchTest("T6", "bench_t6_margins_nominal", MARGINS, "stability margins, nominal point"),
    BenchTest("T7", "bench_t7_margins_connection", MARGINS,
              "stability margins, connection point"),
)
BY_CODE = {t.code: t for t in TESTS}

#: the columns of the side-by-side table per kind: (KPI key, label with unit)
TABLE_ROWS = {
    STEPS: (("rise_90_mean", "rise time to 90 %, mean (s)"),
            ("settle_max", "settling ±5 %, worst (s)"),
            ("overshoot_max", "overshoot, worst (bar)"),
            ("iae", "IAE (bar·s)")),
    DISTURBANCE: (("rmse", "RMSE (bar)"), ("max_error", "max signed error (bar)"),
                  ("iae", "IAE (bar·s)"), ("ise", "ISE (bar²·s)"),
                  ("trapped_error", "trapped error (bar)"),
                  ("recovery_error", "recovery max error (bar)")),
    MARGINS: (("gain_margin_db", f"gain margin (dB), ≥ {CRITERIA.gm_db:g}"),
              ("phase_margin_deg", f"phase margin (°), ≥ {CRITERIA.pm_deg:g}"),
              ("s_max", f"S_max, ≤ {CRITERIA.s_max:g}"),
              ("delay_margin", f"delay margin (s), > {CRITERIA.delay_margin:g}"),
              ("margin_verdict", "margin criteria")),
}
EFFORT_ROWS = (("iaw", "IAW ∫|dz_c/dt| dt"), ("iaa", "IAA ∫|d²z_c/dt²| dt (1/s)"),
               ("estimator_error", "estimator error, max |p̄_bit − p_bit| (bar)"))


def tests(codes: Sequence[str] | None = None) -> list[BenchTest]:
    """The tests of these codes (all seven if None); ValueError names an unknown one."""
    if not codes:
        return list(TESTS)
    unknown = [c for c in codes if c not in BY_CODE]
    if unknown:
        raise ValueError(f"unknown tests {unknown}; known: {', '.join(BY_CODE)}")
    return [BY_CODE[c] for c in codes]


def setpoint(scenario: Scenario, t: np.ndarray, r_0: float) -> np.ndarray:
    """The scenario's set-point r(t) (bar) as steps: its controller section's initial r (else
    ``r_0``), then each controller ``r`` event from its time on. What a controller of your own
    is asked to track when it publishes no ControllerState."""
    r = np.full(len(t), float(scenario.initial.get("controller", {}).get("r", r_0)))
    for e in sorted((e for e in scenario.events if e.node == "controller"
                     and e.parameter == "r"), key=lambda e: e.t):
        r[t >= e.t - 1e-9] = float(e.value)
    return r


def _finite(x: float) -> float:
    return float(x) if x is not None and math.isfinite(x) else math.nan


def score(test: BenchTest, data: Mapping[str, np.ndarray], scenario: Scenario,
          r_0: float = 340.0) -> dict[str, object]:
    """The KPIs of one test's run (T1-T5; T6/T7 add their margins elsewhere): a flat dict of
    numbers (NaN where not applicable), plus ``steps`` (per step) for a step test."""
    t = np.asarray(data["t"], dtype=float)
    r = np.asarray(data.get("r", np.full(len(t), math.nan)), dtype=float)
    if not np.isfinite(r).all():
        r = setpoint(scenario, t, r_0)
    cols = {k: np.asarray(v, dtype=float) for k, v in data.items() if k in (
        "p_bit", "p_bit_est", "q_bit", "q_bit_est", "u_c", "z_c", "saturated")}
    run = compute_kpis({"t": t, "r": r, **cols},
                       event_times=[e.t for e in scenario.events if e.node == "plant"])
    total = run.total
    out: dict[str, object] = {"rmse": total.rmse, "max_error": total.max_error,
                              "iae": total.iae, "ise": total.ise,
                              "iaw": total.z_c_travel, "iaa": total.z_c_effort,
                              "estimator_error": total.max_p_est_error}
    if test.kind == STEPS:
        steps = run.steps
        out["steps"] = [{"t": s.t_start, "from": s.r_before, "to": s.r_target,
                         "rise_90": s.time_to_90, "settle": s.settling_time,
                         "overshoot": s.overshoot} for s in steps]
        out["rise_90_mean"] = float(np.nanmean([s.time_to_90 for s in steps])) \
            if steps else math.nan
        out["settle_max"] = max((s.settling_time for s in steps), default=math.nan)
        out["overshoot_max"] = max((s.overshoot for s in steps), default=math.nan)
    if test.t_trap is not None:
        e = data["p_bit"] - r
        k = int(np.searchsorted(t, test.t_trap))
        out["trapped_error"] = _finite(e[min(k, len(e) - 1)])
        after = e[k:]
        out["recovery_error"] = _finite(after[np.argmax(np.abs(after))]) if len(after) \
            else math.nan
    return out


def margin_scores(m: Margins) -> dict[str, object]:
    """The T6/T7 KPIs of margins identified from a run, with their verdict against the
    criteria (``margin_verdict``: pass, or fail and what missed; ``margin_failures``)."""
    return {"gain_margin_db": m.gm_db, "phase_margin_deg": m.pm_deg, "s_max": m.s_max,
            "delay_margin": m.delay_margin, "f_c": m.f_c,
            "margin_verdict": CRITERIA.verdict(m),
            "margin_failures": list(CRITERIA.check(m).values())}


def _cell(value: object) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1e4 else f"{value:.3e}"
    return str(value)


def table_rows(results: Mapping[str, Mapping[str, Mapping[str, object]]]
               ) -> list[tuple[str, str, list[str]]]:
    """(test, KPI label, one cell per controller) for every test any controller ran."""
    names = list(results)
    rows = []
    for test in TESTS:
        if not any(test.code in results[n] for n in names):
            continue
        for key, label in TABLE_ROWS[test.kind] + EFFORT_ROWS:
            if test.t_trap is None and key in ("trapped_error", "recovery_error"):
                continue
            cells = [_cell(results[n].get(test.code, {}).get(key)) for n in names]
            rows.append((f"{test.code} {test.title}", label, cells))
    return rows


def markdown(results: Mapping[str, Mapping[str, Mapping[str, object]]],
             about: Mapping[str, Mapping[str, str]]) -> str:
    """The side-by-side report: who is compared (what each regulates, how it ran), then one
    table of every test's KPIs, a column per controller."""
    names = list(results)
    lines = ["# MPD choke-control benchmark: side by side", "",
             "| controller | regulates | run | command |", "|---|---|---|---|"]
    lines += [f"| {n} | {about[n]['regulates']} | {about[n]['run']} | "
              f"`{about[n]['command']}` |" for n in names]
    lines += ["", "Set-point in p_bit (bar). KPIs: mpd_rig.analysis.kpi (docs/benchmark.md).", "",
              "| test | KPI | " + " | ".join(names) + " |",
              "|---|---|" + "---|" * len(names)]
    previous = None
    for test, label, cells in table_rows(results):
        lines.append(f"| {test if test != previous else ''} | {label} | "
                     + " | ".join(cells) + " |")
        previous = test
    if any(t in results[n] for n in names for t in ("T6", "T7")):
        lines += ["", f"T6/T7 margin criteria, on the margins identified from the run: "
                  f"{CRITERIA} (mpd_rig.analysis.margins.MarginCriteria)."]
    if any("T7" in results[n] for n in names):
        lines += ["", "T7: with the main pump off the well has a lightly damped U-tube mode "
                  "(0.047 Hz) between the excitation's 0.01 Hz lines; the identified S_max and "
                  "phase margin can miss it (docs/benchmark.md, 'Stability margins')."]
    return "\n".join(lines) + "\n"
