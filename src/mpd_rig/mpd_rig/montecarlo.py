"""Monte Carlo robustness study: a scenario over N random plants, L1 against the PI baseline.

The N plants run in chunks of :data:`CHUNK` plants; each chunk is one batch through the rig's
own runtimes (:class:`~mpd_rig.simulation.Rig` with per-run arrays), so each run is, to
rounding, the single offline run of that plant. Where the chunks run (in process or on Dask
workers) and how they are stored is :mod:`mpd_rig.study_workers` and :mod:`mpd_rig.study_store`.

Plant draws (independent, uniform): chunk i draws with ``default_rng`` of the i-th child of
``numpy.random.SeedSequence(seed).spawn(...)``, CHUNK values per parameter in the order of
:data:`RANGES`, and keeps the first as many as it has plants; so plant j of a seed is the same
whatever N and wherever its chunk runs. F_a, ρ_a, β_a, M_a are scaled by U(0.7, 1.3),
U(0.95, 1.05), U(0.7, 1.3), U(0.8, 1.2) of the nominal values; input delay τ ~ U(0, 1) s;
actuator damping ζ ~ U(0.5, 1.0). The L1 predictor's delay is τ_0 = 0.9 τ (the paper's Remark 2
setting: a known delay, 10 % under-estimated). The estimator and both controllers keep their
nominal design.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from mpd_common.scenario import Scenario

from . import nominal
from .kpi import iae, settling_time
from .simulation import Rig

#: per plant parameter: (low, high) of the uniform draw, and whether it scales the nominal.
RANGES: dict[str, tuple[float, float, bool]] = {
    "F_a": (0.7, 1.3, True),
    "rho_a": (0.95, 1.05, True),
    "beta_a": (0.7, 1.3, True),
    "M_a": (0.8, 1.2, True),
    "tau": (0.0, 1.0, False),
    "actuator_zeta": (0.5, 1.0, False),
}
TAU_0_FRACTION = 0.9  #: the L1 predictor's τ_0 as a fraction of the plant's input delay
#: plants per chunk, one vectorised batch per controller: 2 × 1000 runs of 100 s take about
#: 8 s, half of it the per-step cost the batch shares; a 1000-plant study stays one batch, and
#: a 100 000-plant one is 100 chunks to spread over workers, show progress and resume from.
CHUNK = 1000
CONTROLLERS = ("l1", "pi")
METRICS = ("iae", "overshoot", "settle", "ok")  #: per-run metrics, see :func:`metrics`
PERCENTILES = (5, 50, 95)
BAND = 1.0  #: settling band around r (bar)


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


#: bounds per scenario, from the paper claims and the README's robustness claim.
BOUNDS: dict[str, Bounds] = {
    name: Bounds(35.0, 1.0, 3.0, source="robustness claim: ±1 bar of r from 35 s, overshoot "
                 "≤ 3 bar (paper's ±1 bar by 25 s relaxed for off-nominal plants)")
    for name in ("paper_integrated", "paper_decoupled", "pi_integrated")
}
BOUNDS["paper_delay_compensated"] = Bounds(40.0, 1.0, 3.0, source="paper: ±1 bar from 40 s; "
                                           "overshoot ≤ 3 bar")
BOUNDS["paper_pump_drop"] = Bounds(65.0, 1.0, 3.0, 40.0, 5.0, source="paper Fig. 11: ≤ 5 bar "
                                   "after the drop at 40 s, ±1 bar from 65 s; overshoot ≤ 3 bar")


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


def draw_chunk(seed: np.random.SeedSequence, size: int, chunk: int = CHUNK
               ) -> dict[str, np.ndarray]:
    """One chunk's plants (arrays of size): per parameter, in the order of RANGES, the first
    size of chunk draws, so a partial chunk holds the first plants of the full one."""
    rng = np.random.default_rng(seed)
    base = nominal.plant_params()
    plants = {}
    for name, (lo, hi, relative) in RANGES.items():
        draw = rng.uniform(lo, hi, chunk)[:size]
        plants[name] = draw * getattr(base, name) if relative else draw
    return plants


def draw_plants(n: int, seed: int, chunk: int = CHUNK) -> dict[str, np.ndarray]:
    """N random plants: per-run plant parameters (arrays of N), chunk after chunk."""
    sizes = chunk_sizes(n, chunk)
    parts = [draw_chunk(s, size, chunk)
             for s, size in zip(chunk_seeds(seed, len(sizes)), sizes, strict=True)]
    return {name: np.concatenate([part[name] for part in parts]) for name in RANGES}


def controller_batch(plants: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The controller's per-run values for these plants: τ_0 = 0.9 τ."""
    return {"tau_0": TAU_0_FRACTION * plants["tau"]}


def run_batch(scenario: Scenario, plants: Mapping[str, np.ndarray], controller_type: str,
              overrides: Mapping[str, Mapping[str, object]] | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the scenario on every plant at once: (t (K,), r (K,), p_bit (K, N)), r held."""
    ov = {node: dict(values) for node, values in (overrides or {}).items()}
    ov.setdefault("controller", {})["controller_type"] = controller_type
    rig = Rig(scenario, ov, batch={"plant": plants, "controller": controller_batch(plants)})
    n = len(next(iter(plants.values())))
    t, r = np.empty(rig.samples), np.full(rig.samples, np.nan)
    p = np.empty((rig.samples, n))
    r_held = np.nan
    for k, (s, _, ctl) in enumerate(rig.steps()):
        if ctl.command is not None:
            r_held = ctl.command.r
        t[k], r[k], p[k] = s.t, r_held, s.p_bit
    return t, r, p


def metrics(t: np.ndarray, r: np.ndarray, p: np.ndarray, bounds: Bounds) -> dict[str, np.ndarray]:
    """Per run: IAE (bar·s), overshoot max(p − r, 0) (bar), settling time into ±BAND of r for
    good (s; the duration if never), and whether the run meets the bounds. IAE and the
    settling time are mpd_rig.kpi's (the one definition: held samples, interpolated entry)."""
    err = p - r[:, None]
    overshoot = np.maximum(err.max(axis=0), 0.0)
    settle = settling_time(t, err, BAND)
    settle = np.where(np.isnan(settle), t[-1], settle)
    late = t >= bounds.t_settle
    after_event = t >= bounds.t_event
    ok = (np.abs(err[late]).max(axis=0) <= bounds.band) & (overshoot <= bounds.overshoot)
    if after_event.any():
        ok &= np.abs(err[after_event]).max(axis=0) <= bounds.event_band
    return {"iae": iae(t, err), "overshoot": overshoot, "settle": settle, "ok": ok}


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
              chunk: int = CHUNK) -> ChunkResult:
    """Draw one chunk's plants and run both controllers on them."""
    plants = draw_chunk(seed, size, chunk)
    return ChunkResult(plants, {c: metrics(*run_batch(scenario, plants, c), bounds)
                                for c in CONTROLLERS})


def study_result(scenario_name: str, seed: int, bounds: Bounds,
                 chunks: Sequence[ChunkResult]) -> dict:
    """The study from its chunks (in chunk order): per-run metrics, summary statistics, win
    rate."""
    plants = {k: np.concatenate([c.plants[k] for c in chunks]) for k in RANGES}
    runs = {c: {k: np.concatenate([part.runs[c][k] for part in chunks])
                for k in METRICS} for c in CONTROLLERS}
    summary = {}
    for c, m in runs.items():
        summary[c] = {"pass_rate": float(np.mean(m["ok"]))}
        for key in ("iae", "overshoot", "settle"):
            summary[c][key] = dict(zip((f"p{q}" for q in PERCENTILES),
                                       np.percentile(m[key], PERCENTILES).tolist(), strict=True))
    diff = runs["l1"]["iae"] - runs["pi"]["iae"]
    win = float(np.mean(diff < 0.0) + 0.5 * np.mean(diff == 0.0))
    return {"scenario": scenario_name, "runs": len(diff), "seed": seed,
            "ranges": {k: {"low": lo, "high": hi, "relative_to_nominal": rel}
                       for k, (lo, hi, rel) in RANGES.items()},
            "tau_0_fraction": TAU_0_FRACTION,
            "bounds": {"t_settle": bounds.t_settle, "band": bounds.band,
                       "overshoot": bounds.overshoot, "t_event": bounds.t_event,
                       "event_band": bounds.event_band, "source": bounds.source},
            "settling_band": BAND, "summary": summary, "l1_win_rate_iae": win,
            "plants": {k: v.tolist() for k, v in plants.items()},
            "per_run": {c: {k: v.tolist() for k, v in m.items()} for c, m in runs.items()}}


def format_table(result: Mapping) -> str:
    """The study as a text table: pass rate and p5/p50/p95 of IAE, overshoot, settling time."""
    head = (f"{'controller':10s} {'pass':>6s}   {'IAE (bar s) p5/p50/p95':>24s}   "
            f"{'overshoot (bar)':>20s}   {'settle ±1 bar (s)':>20s}")
    lines = [head]
    for c, s in result["summary"].items():
        cols = [" / ".join(f"{s[k][f'p{q}']:.{d}f}" for q in PERCENTILES)
                for k, d in (("iae", 1), ("overshoot", 2), ("settle", 1))]
        lines.append(f"{c:10s} {100 * s['pass_rate']:5.1f}%   {cols[0]:>24s}   {cols[1]:>20s}   "
                     f"{cols[2]:>20s}")
    lines.append(f"L1 beats PI on IAE in {100 * result['l1_win_rate_iae']:.1f} % of the "
                 f"{result['runs']} plants (seed {result['seed']})")
    return "\n".join(lines)


def plot(path, result: Mapping) -> None:
    """Histograms of IAE, overshoot and settling time per controller, and L1 vs PI IAE."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per_run = result["per_run"]
    fig, axes = plt.subplots(1, 4, figsize=(17, 4))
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
    fig.suptitle(f"{result['scenario']}: {result['runs']} random plants, seed {result['seed']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
