"""Monte Carlo robustness study: a scenario over N random plants, L1 against the PI baseline.

The N plants run in chunks of :data:`CHUNK` plants; each chunk is one batch through the rig's
own runtimes (:class:`~mpd_rig.offline.simulation.Rig` with per-run arrays), so each run is, to
rounding, the single offline run of that plant. Where the chunks run (in process or on Dask
workers) and how they are stored is :mod:`mpd_rig.montecarlo.workers` and
:mod:`mpd_rig.montecarlo.store`.

Plant draws (independent, uniform): chunk i draws with ``default_rng`` of the i-th child of
``numpy.random.SeedSequence(seed).spawn(...)``, CHUNK values per parameter in the order of
:data:`RANGES`, and keeps the first as many as it has plants; so plant j of a seed is the same
whatever N and wherever its chunk runs. F_a, ρ_a, β_a, M_a are scaled by U(0.7, 1.3),
U(0.95, 1.05), U(0.7, 1.3), U(0.8, 1.2) of the nominal values; input delay τ ~ U(0, 1) s;
actuator damping ζ ~ U(0.5, 1.0). Then, from the same generator, the L1 predictor's delay
error e ~ U(lo, hi) (default :data:`TAU_0_ERROR`, U(−0.5, 0.5)): its delay is τ_0 = τ (1 + e),
an unknown or mis-estimated delay (Remark 2's known delay is e = 0). The estimator and both
controllers keep their nominal design.

A study runs each plant for :attr:`Settings.duration` (default 300 s, long enough to show a
slowly growing oscillation) and a run passes if it meets the scenario's :class:`Bounds` and
the sustained-oscillation bound :class:`Oscillation` (p_bit and the command settled over the
last 100 s). Each plant's loop is also linearised (:func:`linear_metrics`): its largest pole
and its peak sensitivity S_max, for both controllers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from mpd_common.scenario import Scenario
from mpd_l1_controller.params import L1Params

from ..analysis.kpi import iae, settling_time
from ..analysis.linear_loop import loop_model
from ..offline import nominal
from ..offline.simulation import Rig

#: per plant parameter: (low, high) of the uniform draw, and whether it scales the nominal.
RANGES: dict[str, tuple[float, float, bool]] = {
    "F_a": (0.7, 1.3, True),
    "rho_a": (0.95, 1.05, True),
    "beta_a": (0.7, 1.3, True),
    "M_a": (0.8, 1.2, True),
    "tau": (0.0, 1.0, False),
    "actuator_zeta": (0.5, 1.0, False),
}
TAU_0_ERROR = (-0.5, 0.5)  #: default range of e, τ_0 = τ (1 + e), drawn uniformly
DRAWN = (*RANGES, "tau_0_error")  #: what a chunk draws per plant, in this order
DURATION = 300.0  #: default length of a study's runs (s)
#: plants per chunk, one vectorised batch per controller: 2 × 1000 runs of 100 s take about
#: 8 s, half of it the per-step cost the batch shares; a 1000-plant study stays one batch, and
#: a 100 000-plant one is 100 chunks to spread over workers, show progress and resume from.
CHUNK = 1000
CONTROLLERS = ("l1", "pi")
#: per-run metrics, see :func:`metrics`, and of each plant's linearised loop, see
#: :func:`linear_metrics`
METRICS = ("iae", "iae_event", "overshoot", "settle", "p_bit_pp", "u_c_pp", "bounds_ok",
           "short_ok", "ok", "radius", "s_max", "f_s_max")
PERCENTILES = (5, 50, 95)
S_MAX_PERCENTILES = (5, 50, 95, 99, 100)
BAND = 1.0  #: settling band around r (bar)
SHORT = 100.0  #: s; ``short_ok``: the bounds over the first SHORT s only (a 100 s run's verdict)
#: frequencies of the S_max search (Hz): 2000 log-spaced up to the control Nyquist frequency
#: 1/(2T) = 10 Hz, then refined around the peak
F_GRID = np.geomspace(1e-3, 10.0, 2000)
WORST = 10  #: plants listed as the worst of a study, per controller


@dataclass(frozen=True)
class Oscillation:
    """The sustained-oscillation bound of a pass: over the last ``window`` s of a run, p_bit's
    peak-to-peak below ``p_bit`` and the command's below ``u_c``."""

    window: float = 100.0  #: s
    p_bit: float = 0.1  #: bar
    u_c: float = 0.01  #: opening

    def __post_init__(self) -> None:
        for name in ("window", "p_bit", "u_c"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"the oscillation bound's {name} must be positive, got "
                                 f"{value}")

    def __str__(self) -> str:
        return (f"over the last {self.window:g} s p_bit peak-to-peak < {self.p_bit:g} bar and "
                f"the command's < {self.u_c:g}")


@dataclass(frozen=True)
class Settings:
    """What a study draws and runs, beyond the scenario: the range of the predictor's delay
    error e (τ_0 = τ (1 + e), e ~ U(lo, hi)), the run length and the oscillation bound."""

    tau_0_error: tuple[float, float] = TAU_0_ERROR
    duration: float = DURATION  #: s
    oscillation: Oscillation = Oscillation()

    def __post_init__(self) -> None:
        lo, hi = self.tau_0_error
        if not (math.isfinite(lo) and math.isfinite(hi) and -1.0 <= lo <= hi):
            raise ValueError(f"the delay error range needs -1 <= low <= high (τ_0 = τ (1 + e) "
                             f">= 0), got {lo}, {hi}")
        if not (math.isfinite(self.duration) and self.duration > self.oscillation.window):
            raise ValueError(f"the runs ({self.duration} s) must be longer than the "
                             f"oscillation window ({self.oscillation.window} s)")

    def describe(self) -> str:
        """One line: the delay error, the run length and the oscillation bound."""
        lo, hi = self.tau_0_error
        e = f"e = {lo:g}" if lo == hi else f"e ~ U({lo:g}, {hi:g})"
        return (f"τ_0 = τ (1 + e), {e}; runs of {self.duration:g} s; a pass meets the bounds "
                f"and, {self.oscillation}")

    def as_dict(self) -> dict:
        """As results.json and the manifest state it."""
        return {"tau_0_error": {"low": self.tau_0_error[0], "high": self.tau_0_error[1],
                                "distribution": "uniform", "tau_0": "tau * (1 + e)"},
                "duration": self.duration,
                "oscillation": {"window": self.oscillation.window,
                                "p_bit_peak_to_peak": self.oscillation.p_bit,
                                "u_c_peak_to_peak": self.oscillation.u_c}}


@dataclass(frozen=True)
class Bounds:
    """A run meets the scenario's bounds if |p_bit − r| ≤ band from t_settle on and
    p_bit − r never exceeds overshoot; from_event adds |p_bit − r| ≤ event_band from t_event."""

    t_settle: float  #: s
    band: float  #: bar
    overshoot: float  #: bar
    t_event: float = np.inf  #: s
    event_band: float = np.inf  #: bar
    source: str = ""


#: bounds per scenario, from the paper claims and the robustness claim (docs/model.md, "The
#: paper's claims").
BOUNDS: dict[str, Bounds] = {
    name: Bounds(35.0, 1.0, 3.0, source="robustness claim: ±1 bar of r from 35 s, overshoot "
                 "≤ 3 bar (paper's ±1 bar by 25 s relaxed for off-nominal plants)")
    for name in ("paper_integrated", "paper_decoupled", "pi_integrated")
}
BOUNDS["paper_delay_compensated"] = Bounds(40.0, 1.0, 3.0, source="paper: ±1 bar from 40 s; "
                                           "overshoot ≤ 3 bar")
BOUNDS["paper_pump_drop"] = Bounds(65.0, 1.0, 3.0, 40.0, 5.0, source="paper Fig. 11: ≤ 5 bar "
                                   "after the drop at 40 s, ±1 bar from 65 s; overshoot ≤ 3 bar")


DEFAULTS = Settings()  #: a study's settings unless told otherwise


def chunk_sizes(n: int, chunk: int = CHUNK) -> list[int]:
    """Plants per chunk of an N-plant study: full chunks, then the rest."""
    if n < 1:
        raise ValueError(f"need at least one run, got {n}")
    if chunk < 1:
        raise ValueError(f"need at least one plant per chunk, got {chunk}")
    return [min(chunk, n - start) for start in range(0, n, chunk)]


def chunk_seeds(seed: int, chunks: int) -> list[np.random.SeedSequence]:
    """The seed of each chunk: the children of ``SeedSequence(seed)``, in chunk order."""
    if seed < 0:
        raise ValueError(f"the seed must be a non-negative integer, got {seed}")
    return np.random.SeedSequence(seed).spawn(chunks)


def draw_chunk(seed: np.random.SeedSequence, size: int, chunk: int = CHUNK,
               tau_0_error: tuple[float, float] = TAU_0_ERROR) -> dict[str, np.ndarray]:
    """One chunk's plants (arrays of size): per parameter, in the order of RANGES, then the
    delay error e ~ U(tau_0_error), the first size of chunk draws, so a partial chunk holds
    the first plants of the full one."""
    rng = np.random.default_rng(seed)
    base = nominal.plant_params()
    plants = {}
    for name, (lo, hi, relative) in RANGES.items():
        draw = rng.uniform(lo, hi, chunk)[:size]
        plants[name] = draw * getattr(base, name) if relative else draw
    plants["tau_0_error"] = rng.uniform(*tau_0_error, chunk)[:size]
    return plants


def draw_plants(n: int, seed: int, chunk: int = CHUNK,
                tau_0_error: tuple[float, float] = TAU_0_ERROR) -> dict[str, np.ndarray]:
    """N random plants: per-run plant parameters and delay errors (arrays of N), chunk after
    chunk."""
    sizes = chunk_sizes(n, chunk)
    parts = [draw_chunk(s, size, chunk, tau_0_error)
             for s, size in zip(chunk_seeds(seed, len(sizes)), sizes, strict=True)]
    return {name: np.concatenate([part[name] for part in parts]) for name in DRAWN}


def controller_batch(plants: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The controller's per-run values for these plants: τ_0 = τ (1 + e)."""
    return {"tau_0": plants["tau"] * (1.0 + plants["tau_0_error"])}


def run_batch(scenario: Scenario, plants: Mapping[str, np.ndarray], controller_type: str,
              overrides: Mapping[str, Mapping[str, object]] | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the scenario on every plant at once: (t (K,), r (K,), p_bit (K, N), u_c (K, N)),
    r and the command held between control periods."""
    ov = {node: dict(values) for node, values in (overrides or {}).items()}
    ov.setdefault("controller", {})["controller_type"] = controller_type
    rig = Rig(scenario, ov, batch={"plant": {k: plants[k] for k in RANGES},
                                   "controller": controller_batch(plants)})
    n = len(plants["tau"])
    t, r = np.empty(rig.samples), np.full(rig.samples, np.nan)
    p, u = np.empty((rig.samples, n)), np.empty((rig.samples, n))
    r_held, u_held = np.nan, np.full(n, np.nan)
    for k, (s, _, ctl) in enumerate(rig.steps()):
        if ctl.command is not None:
            r_held, u_held = ctl.command.r, ctl.command.u_c
        t[k], r[k], p[k], u[k] = s.t, r_held, s.p_bit, u_held
    return t, r, p, u


def metrics(t: np.ndarray, r: np.ndarray, p: np.ndarray, u: np.ndarray, bounds: Bounds,
            oscillation: Oscillation | None = Oscillation()) -> dict[str, np.ndarray]:
    """Per run: IAE (bar·s), IAE from the scenario's event on (iae_event, bar·s: the
    disturbance's share; 0 without an event), overshoot max(p − r, 0) (bar), settling time
    into ±BAND of r for good (s; the duration if never), the peak-to-peak of p_bit (bar) and
    of the command u_c over the oscillation window at the end, whether the run meets the
    bounds (bounds_ok; over its first SHORT s only: short_ok) and whether it passes: the
    bounds and the oscillation bound (ok). With ``oscillation`` None a pass is the bounds
    alone and the peak-to-peaks are NaN. IAE and the settling time are mpd_rig.analysis.kpi's
    (the one definition: held samples, interpolated entry)."""
    if oscillation is not None and t[-1] - t[0] < oscillation.window:
        raise ValueError(f"the run ({t[-1] - t[0]:g} s) is shorter than the oscillation "
                         f"window ({oscillation.window:g} s)")
    err = p - r[:, None]
    overshoot = np.maximum(err.max(axis=0), 0.0)
    settle = settling_time(t, err, BAND)
    settle = np.where(np.isnan(settle), t[-1], settle)

    def meets(upto: float) -> np.ndarray:
        seen = t <= upto
        late, after_event = seen & (t >= bounds.t_settle), seen & (t >= bounds.t_event)
        ok = (np.abs(err[late]).max(axis=0, initial=0.0) <= bounds.band) & (
            np.maximum(err[seen].max(axis=0), 0.0) <= bounds.overshoot)
        if after_event.any():
            ok &= np.abs(err[after_event]).max(axis=0) <= bounds.event_band
        return ok

    bounds_ok = meets(np.inf)
    if oscillation is None:
        p_pp = u_pp = np.full(p.shape[1], np.nan)
        ok = bounds_ok
    else:
        end = t > t[-1] - oscillation.window
        p_pp, u_pp = np.ptp(p[end], axis=0), np.ptp(u[end], axis=0)
        ok = bounds_ok & (p_pp < oscillation.p_bit) & (u_pp < oscillation.u_c)
    after = t >= bounds.t_event
    iae_event = iae(t[after], err[after]) if after.sum() > 1 else np.zeros(p.shape[1])
    return {"iae": iae(t, err), "iae_event": iae_event, "overshoot": overshoot,
            "settle": settle, "p_bit_pp": p_pp, "u_c_pp": u_pp, "bounds_ok": bounds_ok,
            "short_ok": meets(t[0] + SHORT), "ok": ok}


def linear_metrics(scenario: Scenario, plants: Mapping[str, np.ndarray], controller_type: str,
                   overrides: Mapping[str, Mapping[str, object]] | None = None
                   ) -> dict[str, np.ndarray]:
    """Per plant, its loop linearised at the scenario's set-point and initial flows
    (:func:`mpd_rig.analysis.linear_loop.loop_model` with the plant's drawn parameters, its delay
    τ and the L1's τ_0, as :func:`mpd_rig.analysis.margins.analytic_response` does for a
    scenario): radius,
    the largest |z| of its discrete poles but the L1's two neutral ones at z = 1 (> 1: unstable;
    the eigenvalues of the one-period map, an exact verdict for the sampled loop), and s_max,
    max |S| over F_GRID refined around the peak, at f_s_max (Hz)."""
    ov = {node: dict(values) for node, values in (overrides or {}).items()}
    ov.setdefault("controller", {})["controller_type"] = controller_type
    rig = Rig(scenario, ov)
    plant, est, ctl = rig.plant.plant, rig.estimator, rig.controller
    if abs(est.T - plant.dt) > 1e-12:
        raise ValueError(f"the linearised loop needs the estimator at the plant's sample time "
                         f"{plant.dt} s, got {est.T} s")
    estimator = est.estimator.params if ctl.params["feedback"] == "estimate" else None
    design = ctl.controller.params
    tau_0 = controller_batch(plants)["tau_0"]
    n = len(plants["tau"])
    neutral = 2 if isinstance(design, L1Params) else 0  # ω̂, θ̂, σ̂ leaving η̂ unchanged
    out = {k: np.empty(n) for k in ("radius", "s_max", "f_s_max")}
    for i in range(n):
        params = plant.params.replace(**{k: float(plants[k][i]) for k in RANGES if k != "tau"})
        controller = (design.replace(tau_0=float(tau_0[i])) if isinstance(design, L1Params)
                      else design)
        model = loop_model(controller, float(plants["tau"][i]), ctl.r_eff, ctl.T, params,
                           plant.inputs, estimator, plant.dt)
        poles = model.poles()
        if poles.neutral != neutral:
            raise ValueError(f"plant {i}: {poles.neutral} poles at z = 1 where the loop has "
                             f"{neutral} neutral ones ({poles})")
        s = np.abs(model.sensitivity(F_GRID))
        k = int(np.argmax(s))
        fine = np.linspace(F_GRID[max(k - 1, 0)], F_GRID[min(k + 1, len(F_GRID) - 1)], 101)
        s_fine = np.abs(model.sensitivity(fine))
        j = int(np.argmax(s_fine))
        out["radius"][i], out["s_max"][i], out["f_s_max"][i] = poles.radius, s_fine[j], fine[j]
    return out


def bounds_for(scenario_name: str) -> Bounds:
    """The Monte Carlo bounds of a scenario; ValueError for a scenario without them."""
    if scenario_name not in BOUNDS:
        raise ValueError(f"no Monte Carlo bounds for scenario {scenario_name!r}; known: "
                         f"{', '.join(sorted(BOUNDS))}")
    return BOUNDS[scenario_name]


@dataclass(frozen=True)
class ChunkResult:
    """One chunk's plants (parameter → (size,)) and per-run metrics (controller → metric →
    (size,))."""

    plants: dict[str, np.ndarray]
    runs: dict[str, dict[str, np.ndarray]]


def run_chunk(scenario: Scenario, bounds: Bounds, seed: np.random.SeedSequence, size: int,
              chunk: int = CHUNK, settings: Settings = DEFAULTS) -> ChunkResult:
    """Draw one chunk's plants and run both controllers on them (the scenario lasting
    settings.duration), each plant's linearised loop beside."""
    plants = draw_chunk(seed, size, chunk, settings.tau_0_error)
    scenario = dataclasses.replace(scenario, duration=settings.duration)
    return ChunkResult(plants, {c: metrics(*run_batch(scenario, plants, c), bounds,
                                           settings.oscillation)
                                | linear_metrics(scenario, plants, c) for c in CONTROLLERS})


def _percentiles(values: np.ndarray, qs: Sequence[int]) -> dict[str, float | None]:
    """p<q> of values (None for none)."""
    if not len(values):
        return {f"p{q}": None for q in qs}
    return dict(zip((f"p{q}" for q in qs), np.percentile(values, qs).tolist(), strict=True))


def _worst(plants: Mapping[str, np.ndarray], m: Mapping[str, np.ndarray], seed: int
           ) -> list[dict]:
    """The WORST plants of a controller: the linearly unstable first (largest pole first),
    then the largest S_max; each with its index, drawn parameters, τ_0 and verdicts."""
    order = np.lexsort((-m["s_max"], -np.where(m["radius"] > 1.0, m["radius"], 0.0)))
    tau_0 = controller_batch(plants)["tau_0"]
    return [{"plant": f"seed {seed} plant {i}", "index": int(i),
             **{k: float(plants[k][i]) for k in DRAWN}, "tau_0": float(tau_0[i]),
             "radius": float(m["radius"][i]), "linearly_stable": bool(m["radius"][i] < 1.0),
             "s_max": float(m["s_max"][i]), "f_s_max": float(m["f_s_max"][i]),
             "ok": bool(m["ok"][i]), "bounds_ok": bool(m["bounds_ok"][i]),
             "p_bit_pp": float(m["p_bit_pp"][i]), "u_c_pp": float(m["u_c_pp"][i])}
            for i in order[:WORST]]


def win_rate(l1: np.ndarray, pi: np.ndarray) -> float:
    """The share of runs where the L1's IAE is below the PI's (a tie counts half)."""
    diff = np.asarray(l1) - np.asarray(pi)
    return float(np.mean(diff < 0.0) + 0.5 * np.mean(diff == 0.0))


def study_result(scenario_name: str, seed: int, bounds: Bounds,
                 chunks: Sequence[ChunkResult], settings: Settings = DEFAULTS) -> dict:
    """The study from its chunks (in chunk order): per-run metrics, summary statistics, win
    rate, the linearised loops' verdicts and the worst plants."""
    plants = {k: np.concatenate([c.plants[k] for c in chunks]) for k in DRAWN}
    runs = {c: {k: np.concatenate([part.runs[c][k] for part in chunks])
                for k in METRICS} for c in CONTROLLERS}
    close = np.abs(plants["tau"] - controller_batch(plants)["tau_0"]) <= 0.2
    osc = settings.oscillation
    summary = {}
    for c, m in runs.items():
        stable = m["radius"] < 1.0
        summary[c] = {
            "pass_rate": float(np.mean(m["ok"])),
            "failed": {"bounds": int(np.sum(~m["bounds_ok"])),
                       "p_bit_oscillation": int(np.sum(m["p_bit_pp"] >= osc.p_bit)),
                       "u_c_oscillation": int(np.sum(m["u_c_pp"] >= osc.u_c)),
                       "passing_the_bounds_over_the_first_100_s":
                           int(np.sum(~m["ok"] & m["short_ok"]))},
            "linearly_unstable": int(np.sum(~stable)),
            "linearly_unstable_passing": int(np.sum(~stable & m["ok"])),
            "linearly_stable_failing": int(np.sum(stable & ~m["ok"])),
            "s_max": _percentiles(m["s_max"][stable], S_MAX_PERCENTILES),
            "s_max_delay_error_within_0.2_s": _percentiles(m["s_max"][stable & close],
                                                           S_MAX_PERCENTILES)}
        for key in ("iae", "overshoot", "settle"):
            summary[c][key] = _percentiles(m[key], PERCENTILES)
    win = win_rate(runs["l1"]["iae"], runs["pi"]["iae"])
    win_event = (win_rate(runs["l1"]["iae_event"], runs["pi"]["iae_event"])
                 if math.isfinite(bounds.t_event) else None)
    if win_event is not None:
        for c, m in runs.items():
            summary[c]["iae_event"] = _percentiles(m["iae_event"], PERCENTILES)
    return {"scenario": scenario_name, "runs": len(plants["tau"]), "seed": seed,
            "ranges": {k: {"low": lo, "high": hi, "relative_to_nominal": rel}
                       for k, (lo, hi, rel) in RANGES.items()},
            "study_settings": settings.as_dict(),
            "pass_definition": f"{bounds.source}; and {osc}",
            "bounds": {"t_settle": bounds.t_settle, "band": bounds.band,
                       "overshoot": bounds.overshoot, "t_event": bounds.t_event,
                       "event_band": bounds.event_band, "source": bounds.source},
            "linearised": "each plant's loop linearised at the set-point and the initial flows "
                          "(mpd_rig.analysis.linear_loop); unstable: a pole outside the unit "
                          "circle "
                          "(the two neutral ones at z = 1 left out); S_max over the stable "
                          "plants, max |S| on 2000 frequencies up to 10 Hz",
            "settling_band": BAND, "summary": summary, "l1_win_rate_iae": win,
            "l1_win_rate_iae_event": win_event,
            "worst": {c: _worst(plants, m, seed) for c, m in runs.items()},
            "plants": {k: v.tolist() for k, v in plants.items()},
            "per_run": {c: {k: v.tolist() for k, v in m.items()} for c, m in runs.items()}}


def summary(result: Mapping) -> dict:
    """The study without its per-plant arrays (``plants``, ``per_run``): what a results file
    of the documentation keeps."""
    return {k: v for k, v in result.items() if k not in ("plants", "per_run")}


def format_table(result: Mapping) -> str:
    """The study as text: the pass definition; per controller the pass rate and its failures,
    p5/p50/p95 of IAE, overshoot and settling time, the linearised loops (unstable plants,
    S_max percentiles); the worst L1 plants."""
    lines = [f"pass: {result['pass_definition']}"]
    head = (f"{'controller':10s} {'pass':>6s}   {'IAE (bar s) p5/p50/p95':>24s}   "
            f"{'overshoot (bar)':>20s}   {'settle ±1 bar (s)':>20s}")
    lines.append(head)
    for c, s in result["summary"].items():
        cols = [" / ".join(f"{s[k][f'p{q}']:.{d}f}" for q in PERCENTILES)
                for k, d in (("iae", 1), ("overshoot", 2), ("settle", 1))]
        lines.append(f"{c:10s} {100 * s['pass_rate']:5.1f}%   {cols[0]:>24s}   {cols[1]:>20s}   "
                     f"{cols[2]:>20s}")
    lines.append(f"L1 beats PI on IAE in {100 * result['l1_win_rate_iae']:.1f} % of the "
                 f"{result['runs']} plants (seed {result['seed']})")
    if result.get("l1_win_rate_iae_event") is not None:
        t_event = result["bounds"]["t_event"]
        lines.append(f"  from the event at {t_event:g} s on: L1 beats PI on IAE in "
                     f"{100 * result['l1_win_rate_iae_event']:.1f} %; IAE p5/p50/p95 "
                     + "; ".join(f"{c} " + " / ".join(
                         f"{s['iae_event'][f'p{q}']:.1f}" for q in PERCENTILES)
                         for c, s in result["summary"].items()))
    for c, s in result["summary"].items():
        f = s["failed"]
        q = " / ".join("-" if v is None else f"{v:.2f}" for v in s["s_max"].values())
        lines.append(f"{c}: failed the bounds {f['bounds']}, p_bit oscillation "
                     f"{f['p_bit_oscillation']}, command oscillation {f['u_c_oscillation']} "
                     f"({f['passing_the_bounds_over_the_first_100_s']} of the failures meet the "
                     f"bounds over the first 100 s); linearly unstable {s['linearly_unstable']} "
                     f"({s['linearly_unstable_passing']} of them pass); S_max of the stable "
                     f"p{'/'.join(str(p) for p in S_MAX_PERCENTILES)} {q}")
    lines.append("worst L1 plants (linearly unstable first, then by S_max):")
    lines.append(f"  {'plant':>6s} {'tau':>5s} {'tau_0':>5s} {'F_a':>6s} {'beta_a':>6s} "
                 f"{'M_a':>5s} {'zeta':>5s} {'|z|max':>7s} {'S_max':>6s} {'pass':>4s} "
                 f"{'p_pp':>6s} {'u_pp':>6s}")
    base = nominal.plant_params()
    for w in result["worst"]["l1"]:
        lines.append(f"  {w['index']:6d} {w['tau']:5.2f} {w['tau_0']:5.2f} "
                     f"{w['F_a'] / base.F_a:6.3f} {w['beta_a'] / base.beta_a:6.3f} "
                     f"{w['M_a'] / base.M_a:5.3f} {w['actuator_zeta']:5.2f} {w['radius']:7.4f} "
                     f"{w['s_max']:6.2f} {'yes' if w['ok'] else 'no':>4s} {w['p_bit_pp']:6.3f} "
                     f"{w['u_c_pp']:6.4f}")
    lines.append("  (F_a, beta_a, M_a relative to nominal; p_pp bar, u_pp opening, over the "
                 "oscillation window)")
    return "\n".join(lines)


def plot(path, result: Mapping) -> None:
    """Histograms of IAE, overshoot, settling time and the linearly stable plants' S_max per
    controller, and L1 vs PI IAE."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per_run = result["per_run"]
    fig, axes = plt.subplots(1, 5, figsize=(21, 4))
    for ax, (key, label) in zip(axes, (("iae", "IAE (bar s)"), ("overshoot", "overshoot (bar)"),
                                       ("settle", "settling time ±1 bar (s)")), strict=False):
        values = [np.asarray(per_run[c][key]) for c in CONTROLLERS]
        bins = np.histogram_bin_edges(np.concatenate(values), 40)
        for c, v in zip(CONTROLLERS, values, strict=True):
            ax.hist(v, bins=bins, alpha=0.55, label=c.upper())
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.legend()
    l1, pi = (np.asarray(per_run[c]["iae"]) for c in CONTROLLERS)
    ax = axes[3]
    ax.scatter(pi, l1, s=4)
    top = max(l1.max(), pi.max())
    ax.plot([0, top], [0, top], "k--", lw=0.8)
    ax.set_xlabel("IAE PI (bar s)")
    ax.set_ylabel("IAE L1 (bar s)")
    ax = axes[4]
    s_max = {c: np.asarray(per_run[c]["s_max"]) for c in CONTROLLERS}
    stable = {c: np.asarray(per_run[c]["radius"]) < 1.0 for c in CONTROLLERS}
    kept = np.concatenate([s_max[c][stable[c]] for c in CONTROLLERS])
    bins = np.histogram_bin_edges(kept, 40) if len(kept) else 40
    for c in CONTROLLERS:
        ax.hist(s_max[c][stable[c]], bins=bins, alpha=0.55,
                label=f"{c.upper()} ({int(np.sum(~stable[c]))} unstable)")
    ax.set_xlabel("S_max of the linearly stable plants")
    ax.set_ylabel("plants")
    ax.legend()
    fig.suptitle(f"{result['scenario']}: {result['runs']} random plants, seed {result['seed']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
