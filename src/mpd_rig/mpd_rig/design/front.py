"""The trade-off front of the L1 design family: stability margins against the set-point step.

Each design is a set of controller parameters over the ``L1Params`` defaults. Per design:

- T6 and T7 (``bench_t6_margins_nominal``, ``bench_t7_margins_connection``, input delay 0,
  τ_0 = 0): GM, PM, the time-delay margin and S_max of the linearised sampled loop
  (:func:`mpd_rig.analysis.margins.analytic_response`, :func:`mpd_rig.analysis.margins.margins`)
  on ``points`` log-spaced frequencies from 0.01 to 1 Hz;
- the +20 bar step of ``paper_integrated`` (offline): the settling time into ±1 bar of r
  (:func:`mpd_rig.analysis.kpi.settling_time`) and the overshoot max(p_bit − r, 0) (bar);
- optionally ``kick`` and ``loss`` (offline, against the SIMC PI as shipped): the command's
  lowest and highest value, the opening's total travel Σ|Δz_c| and the peak |p_bit − r|;
- optionally the Monte Carlo envelope in the linearised loop (:func:`envelope`): the plants of
  :func:`mpd_rig.montecarlo.study.draw_plants` at 340 bar, 600 l/min, with τ_0 = 0 and with
  τ_0 = τ(1 + e), e ~ U(−0.5, 0.5); per plant the loop's pole radius and S_max;
- optionally the Monte Carlo pump drop (:func:`pump_drop_figures`): the first plants of a
  study's seed, run as the study runs them (300 s, τ_0 = τ(1 + e)), with the design and with
  the SIMC PI: the L1's pass rate and the share of plants where its IAE is below the PI's,
  over the whole run and from the drop on.

:data:`TARGETS` are the margins and time-domain bounds a default design must meet
(docs/model.md, 'The default design'); :func:`misses` lists the ones a design's figures miss.
Pure: no rclpy.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mpd_l1_controller.runtime import ControllerRuntime

from ..analysis.kpi import settling_time
from ..analysis.linear_loop import loop_model
from ..analysis.margins import Margins, analytic_response, margins
from ..montecarlo import study as mc
from ..montecarlo.study import draw_plants
from ..offline import nominal
from ..offline.simulation import simulate
from ..scenarios import get_scenario

MARGIN_POINTS = {"t6": "bench_t6_margins_nominal", "t7": "bench_t7_margins_connection"}
F_MIN, F_MAX = 0.01, 1.0  #: the benchmark's analysis band (Hz)
STEP_SCENARIO = "paper_integrated"  #: +20 bar, 320 → 340 bar, p̄_bit fed back
DISTURBANCES = ("kick", "loss")
PUMP_DROP = "paper_pump_drop"  #: the Monte Carlo scenario of the pump-drop axis
BAND = 1.0  #: settling band around r (bar)
TAU_0_ERROR = (-0.5, 0.5)  #: e of τ_0 = τ(1 + e) in the envelope's mis-estimated delay
#: plant parameters of a Monte Carlo draw that the linearised loop takes (τ apart)
_PLANT_DRAWS = ("F_a", "rho_a", "beta_a", "M_a", "actuator_zeta")


@dataclass(frozen=True)
class Target:
    """One bound of :data:`TARGETS`: ``figure`` ≤ (``upper``) or ≥ the limit."""

    figure: str
    limit: float
    upper: bool
    text: str

    def met(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        return value <= self.limit if self.upper else value >= self.limit


#: the default design's targets (docs/model.md, 'The default design'); kick and loss also need
#: the peak error no worse than the PI's (:func:`misses`), the envelope its own figures
TARGETS: tuple[Target, ...] = (
    *(t for p in MARGIN_POINTS for t in (
        Target(f"{p}_s_max", 2.0, True, f"{p.upper()}: S_max ≤ 2.0"),
        Target(f"{p}_gm_db", 6.0, False, f"{p.upper()}: GM ≥ 6 dB"),
        Target(f"{p}_pm_deg", 35.0, False, f"{p.upper()}: PM ≥ 35°"))),
    Target("t6_delay_margin", 1.0, False, "T6: delay margin > 1.0 s with τ_0 = 0"),
    Target("step_settle", 25.0, True, "+20 bar: ±1 bar by 25 s"),
    Target("step_overshoot", 0.5, True, "+20 bar: overshoot ≤ 0.5 bar"),
    *(t for d in DISTURBANCES for t in (
        Target(f"{d}_u_min", 0.05, False, f"{d}: command ≥ 0.05"),
        Target(f"{d}_u_max", 0.95, True, f"{d}: command ≤ 0.95"),
        Target(f"{d}_travel", 1.2, True, f"{d}: opening's total travel ≤ 1.2"))),
    Target("envelope_unstable_tau_0_zero", 0.0, True,
           "envelope, τ ≤ 0.5 s, τ_0 = 0: no unstable plant"),
    Target("envelope_unstable_tau_0_error", 0.0, True,
           "envelope, τ ≤ 1 s, τ_0 = τ(1 + e): no unstable plant"),
    Target("envelope_s_max_near", 2.5, True,
           "envelope, |τ − τ_0| ≤ 0.2 s: S_max ≤ 2.5"),
    Target("pump_drop_pass", 0.99, False, "Monte Carlo pump drop: L1 pass ≥ 99 %"),
    Target("pump_drop_win", 0.9, False,
           "Monte Carlo pump drop: lower IAE than the PI on ≥ 90 % of the plants"),
)


def controller_params(design: Mapping[str, object]):
    """The L1Params the rig builds from ``design`` (controller parameters over the defaults
    and the well file)."""
    return ControllerRuntime(dict(design)).controller.params


def frequencies(points: int) -> np.ndarray:
    """``points`` log-spaced frequencies over the analysis band (Hz)."""
    if points < 2:
        raise ValueError(f"need at least 2 frequencies, got {points}")
    return np.geomspace(F_MIN, F_MAX, points)


def loop_margins(design: Mapping[str, object], point: str, points: int = 2000) -> Margins:
    """The linearised loop's margins at T6 or T7 (``point``: t6, t7) with the L1 ``design``."""
    if point not in MARGIN_POINTS:
        raise ValueError(f"margin point must be one of {sorted(MARGIN_POINTS)}, got {point!r}")
    overrides = {"controller": {**design, "controller_type": "l1"}}
    return margins(analytic_response(get_scenario(MARGIN_POINTS[point]), frequencies(points),
                                     overrides))


def step(design: Mapping[str, object]) -> tuple[float, float]:
    """The +20 bar step of paper_integrated: (settling time into ±1 bar of r (s; the
    duration if never), overshoot (bar))."""
    run = simulate(get_scenario(STEP_SCENARIO), {"controller": dict(design)})
    t, err = run["t"], run["p_bit"] - run["r"]
    settle = float(settling_time(t, err, BAND))
    return (settle if math.isfinite(settle) else float(t[-1])), float(max(err.max(), 0.0))


def disturbance(design: Mapping[str, object], scenario: str) -> dict[str, float]:
    """A kick or loss run: the command's lowest and highest value, the opening's total
    travel Σ|Δz_c| and the peak |p_bit − r| (bar). ``design`` may set controller_type: pi."""
    run = simulate(get_scenario(scenario), {"controller": dict(design)})
    u, z = run["u_c"], run["z_c"]
    return {"u_min": float(u.min()), "u_max": float(u.max()),
            "travel": float(np.abs(np.diff(z)).sum()),
            "peak_error": float(np.abs(run["p_bit"] - run["r"]).max())}


@dataclass(frozen=True)
class Envelope:
    """Monte Carlo plants through the linearised loop: per plant, τ and τ_0 (s, whole control
    periods), the pole radius (> 1: unstable) and S_max on the frequency grid."""

    tau: np.ndarray
    tau_0: np.ndarray
    radius: np.ndarray
    s_max: np.ndarray
    index: np.ndarray  #: the plant's index in its Monte Carlo draw

    @property
    def unstable(self) -> np.ndarray:
        return self.radius > 1.0


def envelope_plants(n: int, seed: int) -> dict[str, np.ndarray]:
    """The first n Monte Carlo plants of ``seed`` and, per plant, e of τ_0 = τ(1 + e) drawn
    from U(TAU_0_ERROR) by ``default_rng(seed)``."""
    plants = draw_plants(n, seed)
    plants["tau_0_error"] = np.random.default_rng(seed).uniform(*TAU_0_ERROR, n)
    return plants


def envelope(design: Mapping[str, object], plants: Mapping[str, np.ndarray],
             tau_0_error: bool, points: int = 400, tau_max: float | None = None) -> Envelope:
    """The linearised loop at 340 bar, 600 l/min for the plants (:func:`envelope_plants`)
    with τ ≤ ``tau_max`` (s; all if None): τ_0 = 0, or τ_0 = τ(1 + e) with ``tau_0_error``.
    τ and τ_0 are rounded to whole control periods (the controller rounds τ_0 so)."""
    params = controller_params(design)
    T = ControllerRuntime(dict(design)).T
    base, inputs, f = nominal.plant_params(), nominal.inputs(), frequencies(points)
    tau_all = np.asarray(plants["tau"], dtype=float)
    index = np.flatnonzero(tau_all <= (np.inf if tau_max is None else tau_max))
    taus, tau_0s, radius, s_max = [], [], [], []
    for j in index:
        tau = T * round(tau_all[j] / T)
        tau_0 = (T * round(tau_all[j] * (1.0 + plants["tau_0_error"][j]) / T)
                 if tau_0_error else 0.0)
        plant = base.replace(**{k: float(plants[k][j]) for k in _PLANT_DRAWS})
        model = loop_model(params.replace(tau_0=tau_0), tau, T=T, plant=plant, inputs=inputs)
        taus.append(tau)
        tau_0s.append(tau_0)
        radius.append(model.poles().radius)
        s_max.append(float(np.max(np.abs(model.sensitivity(f)))))
    return Envelope(np.array(taus), np.array(tau_0s), np.array(radius), np.array(s_max), index)


def envelope_figures(design: Mapping[str, object], plants: Mapping[str, np.ndarray],
                     points: int = 400) -> dict[str, object]:
    """The envelope's figures: unstable plants with τ_0 = 0 (τ ≤ 0.5 s) and with τ_0 =
    τ(1 + e) (τ ≤ 1 s), the worst S_max where |τ − τ_0| ≤ 0.2 s, the S_max percentiles and
    the worst plants (index, τ, τ_0, radius, S_max)."""
    zero = envelope(design, plants, False, points, tau_max=0.5)
    error = envelope(design, plants, True, points)
    near = np.abs(error.tau - error.tau_0) <= 0.2 + 1e-9
    worst = np.argsort(error.s_max)[::-1][:5]
    return {"envelope_plants": len(error.tau),
            "envelope_unstable_tau_0_zero": int(zero.unstable.sum()),
            "envelope_unstable_tau_0_error": int(error.unstable.sum()),
            "envelope_radius_max": float(max(zero.radius.max(), error.radius.max())),
            "envelope_s_max_near": float(error.s_max[near].max()) if near.any() else math.nan,
            "envelope_s_max_tau_0_zero": float(zero.s_max.max()),
            "envelope_s_max_percentiles": dict(zip(
                ("p50", "p90", "p99", "max"),
                np.percentile(error.s_max, (50, 90, 99, 100)).tolist(), strict=True)),
            "envelope_worst": [{"plant": int(error.index[i]), "tau": float(error.tau[i]),
                                "tau_0": float(error.tau_0[i]),
                                "radius": float(error.radius[i]),
                                "s_max": float(error.s_max[i]),
                                **{k: float(plants[k][error.index[i]]) for k in _PLANT_DRAWS}}
                               for i in worst]}


def pump_drop_metrics(design: Mapping[str, object], plants: Mapping[str, np.ndarray]
                      ) -> dict[str, np.ndarray]:
    """Per plant the Monte Carlo metrics (:func:`mpd_rig.montecarlo.study.metrics`) of the pump drop
    run as a study runs it (its default settings) with ``design`` (controller_type pi: the
    PI as shipped); ``plants`` from :func:`mpd_rig.montecarlo.study.draw_plants`."""
    settings = mc.DEFAULTS
    scenario = dataclasses.replace(get_scenario(PUMP_DROP), duration=settings.duration)
    values = {k: v for k, v in design.items() if k != "controller_type"}
    runs = mc.run_batch(scenario, plants, str(design.get("controller_type", "l1")),
                        {"controller": values})
    return mc.metrics(*runs, mc.bounds_for(PUMP_DROP), settings.oscillation)


def pump_drop_figures(l1: Mapping[str, np.ndarray], pi: Mapping[str, np.ndarray]
                      ) -> dict[str, float]:
    """The pump-drop axis from :func:`pump_drop_metrics` of a design and of the PI: the
    design's pass rate and its win rate on IAE over the whole run and from the drop on."""
    return {"pump_drop_plants": len(l1["ok"]), "pump_drop_pass": float(np.mean(l1["ok"])),
            "pump_drop_win": mc.win_rate(l1["iae"], pi["iae"]),
            "pump_drop_win_event": mc.win_rate(l1["iae_event"], pi["iae_event"])}


def evaluate(design: Mapping[str, object], points: int = 2000, disturbances: bool = False,
             plants: Mapping[str, np.ndarray] | None = None,
             pump_drop: tuple[Mapping[str, np.ndarray], Mapping[str, np.ndarray]] | None = None
             ) -> dict[str, object]:
    """The figures of one design: T6/T7 margins and the step; kick and loss with
    ``disturbances``; the linearised Monte Carlo envelope on ``plants`` if given; the
    pump-drop axis with ``pump_drop`` = (Monte Carlo plants, the PI's metrics on them)."""
    out: dict[str, object] = {}
    for point in MARGIN_POINTS:
        m = loop_margins(design, point, points)
        out |= {f"{point}_gm_db": m.gm_db, f"{point}_pm_deg": m.pm_deg,
                f"{point}_f_c": m.f_c, f"{point}_delay_margin": m.delay_margin,
                f"{point}_s_max": m.s_max}
    out["step_settle"], out["step_overshoot"] = step(design)
    if disturbances:
        for name in DISTURBANCES:
            out |= {f"{name}_{k}": v for k, v in disturbance(design, name).items()}
    if plants is not None:
        out |= envelope_figures(design, plants, min(points, 400))
    if pump_drop is not None:
        drop_plants, pi = pump_drop
        out |= pump_drop_figures(pump_drop_metrics(design, drop_plants), pi)
    return out


def pi_peaks() -> dict[str, float]:
    """The SIMC PI's (as shipped) peak |p_bit − r| on kick and loss (bar)."""
    return {name: disturbance({"controller_type": "pi"}, name)["peak_error"]
            for name in DISTURBANCES}


def misses(figures: Mapping[str, object], pi: Mapping[str, float] | None = None
           ) -> list[str]:
    """The targets a design's figures miss (those it has figures for); with ``pi`` (from
    :func:`pi_peaks`) also a kick or loss peak error above the PI's."""
    out = [t.text for t in TARGETS if t.figure in figures
           and not t.met(float(figures[t.figure]))]
    for name, peak in (pi or {}).items():
        key = f"{name}_peak_error"
        if key in figures and not float(figures[key]) <= peak:
            out.append(f"{name}: peak |p_bit − r| {figures[key]:.3f} above the PI's {peak:.3f}")
    return out


def grid(base: Mapping[str, object], ranges: Mapping[str, Sequence[float]]
         ) -> list[dict[str, object]]:
    """Every combination of the ``ranges`` values over ``base`` (insertion order)."""
    names = list(ranges)
    return [dict(base) | dict(zip(names, values, strict=True))
            for values in itertools.product(*(ranges[n] for n in names))]


def front(records: Sequence[Mapping[str, object]]) -> list[int]:
    """Indices of the records on the front: no other record has a lower worst S_max (T6,
    T7), a longer T6 delay margin and a shorter step, all at least as good and one better."""
    keys = [(max(r["t6_s_max"], r["t7_s_max"]), -r["t6_delay_margin"], r["step_settle"])
            for r in records]
    return [i for i, a in enumerate(keys)
            if not any(all(b_k <= a_k for a_k, b_k in zip(a, b, strict=True)) and b != a
                       for b in keys)]


def write_results(directory: Path, records: Sequence[Mapping[str, object]],
                  meta: Mapping[str, object]) -> tuple[Path, Path]:
    """results.json (meta, every record) and results.csv (a row per design, the meta as
    leading comment lines) in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    js, cs = directory / "results.json", directory / "results.csv"
    js.write_text(json.dumps({"meta": dict(meta), "designs": list(records)}, indent=1,
                             default=float) + "\n")
    columns = sorted({k for r in records for k, v in r.items() if not isinstance(v, list | dict)
                      or k == "design"})
    with cs.open("w", newline="") as fh:
        for key, value in meta.items():
            fh.write(f"# {key}: {json.dumps(value, default=float)}\n")
        writer = csv.writer(fh)
        writer.writerow(columns)
        for r in records:
            writer.writerow([json.dumps(r[c], sort_keys=True) if isinstance(r.get(c), dict)
                             else r.get(c, "") for c in columns])
    return js, cs


def plot(path: Path, records: Sequence[Mapping[str, object]],
         marked: Iterable[tuple[int, str]] = ()) -> None:
    """S_max (worst of T6, T7) against the T6 delay margin, coloured by the step's settling
    time, the front joined, the targets drawn, and the ``marked`` records (index, label)
    labelled; with kick/loss and envelope figures in the records, a third panel: the
    envelope's S_max where |τ − τ_0| ≤ 0.2 s against the command's lowest value on kick and
    loss, coloured by the worse T7 phase margin (the three targets that pull apart); with
    pump-drop figures, a last panel: the share of Monte Carlo pump-drop plants where the L1
    beats the PI on IAE (whole run and from the drop on) against the worse phase margin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.array([max(r["t6_s_max"], r["t7_s_max"]) for r in records])
    dm = np.array([r["t6_delay_margin"] for r in records])
    ts = np.array([r["step_settle"] for r in records])
    third = [i for i, r in enumerate(records) if "envelope_s_max_near" in r and "kick_u_min" in r]
    fourth = [i for i, r in enumerate(records) if "pump_drop_win" in r]
    panels = 2 + bool(third) + bool(fourth)
    fig, axes = plt.subplots(1, panels, figsize=(6.4 * panels, 5))
    ax, bx = axes[0], axes[1]
    sc = ax.scatter(dm, s, c=ts, cmap="viridis", s=18)
    fig.colorbar(sc, ax=ax, label="+20 bar step: settling into ±1 bar (s)")
    on = sorted(front(records), key=lambda i: dm[i])
    ax.plot(dm[on], s[on], "k-", lw=0.8, label="front (S_max, delay margin, step)")
    ax.axhline(2.0, color="r", ls="--", lw=0.8, label="S_max ≤ 2.0")
    ax.axvline(1.0, color="r", ls=":", lw=0.8, label="delay margin > 1 s")
    ax.set_xlabel("T6 delay margin, τ_0 = 0 (s)")
    ax.set_ylabel("S_max, worst of T6 and T7")
    bx.scatter(ts, s, c=dm, cmap="plasma", s=18)
    bx.axhline(2.0, color="r", ls="--", lw=0.8)
    bx.axvline(25.0, color="r", ls=":", lw=0.8, label="±1 bar by 25 s")
    bx.set_xlabel("+20 bar step: settling into ±1 bar (s)")
    bx.set_ylabel("S_max, worst of T6 and T7")
    for i, label in marked:
        for axis, x in ((ax, dm[i]), (bx, ts[i])):
            axis.plot(x, s[i], "r*", ms=14)
            axis.annotate(label, (x, s[i]), textcoords="offset points", xytext=(6, 6))
    if third:
        cx = axes[2]
        low = np.array([min(records[i]["kick_u_min"], records[i]["loss_u_min"]) for i in third])
        near = np.array([records[i]["envelope_s_max_near"] for i in third])
        pm = np.array([records[i]["t7_pm_deg"] for i in third])
        sc3 = cx.scatter(low, near, c=pm, cmap="coolwarm_r", s=22)
        fig.colorbar(sc3, ax=cx, label="T7 phase margin (°)")
        cx.axhline(2.5, color="r", ls="--", lw=0.8, label="envelope S_max ≤ 2.5")
        cx.axvline(0.05, color="r", ls=":", lw=0.8, label="command ≥ 0.05")
        for i, label in marked:
            if i in third:
                j = third.index(i)
                cx.plot(low[j], near[j], "r*", ms=14)
                cx.annotate(label, (low[j], near[j]), textcoords="offset points",
                            xytext=(6, 6))
        cx.set_yscale("log")
        cx.set_xlabel("lowest command on kick and loss")
        cx.set_ylabel("envelope S_max, |τ − τ_0| ≤ 0.2 s (log)")
        cx.legend(fontsize=8)
    if fourth:
        dx = axes[-1]
        pm = np.array([min(r["t6_pm_deg"], r["t7_pm_deg"]) for r in records])
        for key, marker, text in (("pump_drop_win", "o", "whole run"),
                                  ("pump_drop_win_event", "^", "from the drop on")):
            dx.scatter(pm[fourth], [100 * records[i][key] for i in fourth], marker=marker,
                       c=s[fourth], cmap="viridis", s=26, label=f"IAE {text}")
        for i, label in marked:
            if i in fourth:
                dx.plot(pm[i], 100 * records[i]["pump_drop_win"], "r*", ms=14)
                dx.annotate(label, (pm[i], 100 * records[i]["pump_drop_win"]),
                            textcoords="offset points", xytext=(6, 6))
        dx.axhline(90.0, color="r", ls="--", lw=0.8, label="lower IAE on ≥ 90 %")
        dx.axvline(35.0, color="r", ls=":", lw=0.8, label="PM ≥ 35°")
        dx.set_xlabel("phase margin, worse of T6 and T7 (°); colour: S_max")
        dx.set_ylabel("Monte Carlo pump drop: plants with lower IAE than the PI (%)")
        dx.legend(fontsize=8)
    ax.legend(fontsize=8)
    bx.legend(fontsize=8)
    fig.suptitle(f"L1 design family: {len(records)} designs (linearised loop, offline step)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
