"""Monte Carlo robustness study: a scenario over N random plants, L1 against the PI baseline.

The N plants run as one batch through the rig's own runtimes (:class:`~mpd_rig.simulation.Rig`
with per-run arrays), so each run is, to rounding, the single offline run of that plant.

Plant draws (independent, uniform, numpy ``default_rng(seed)``, drawn in the order of
:data:`RANGES`): F_a, ρ_a, β_a, M_a scaled by U(0.7, 1.3), U(0.95, 1.05), U(0.7, 1.3),
U(0.8, 1.2) of the nominal values; input delay τ ~ U(0, 1) s; actuator damping ζ ~ U(0.5, 1.0).
The L1 predictor's delay is τ_0 = 0.9 τ (the paper's Remark 2 setting: a known delay, 10 %
under-estimated). The estimator and both controllers keep their nominal design.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from mpd_common.scenario import Scenario

from . import nominal
from .paper_claims import settle_time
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
CONTROLLERS = ("l1", "pi")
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


def draw_plants(n: int, seed: int) -> dict[str, np.ndarray]:
    """N random plants: per-run plant parameters (arrays of N), in the order of RANGES."""
    if n < 1:
        raise ValueError(f"need at least one run, got {n}")
    rng = np.random.default_rng(seed)
    base = nominal.plant_params()
    plants = {}
    for name, (lo, hi, relative) in RANGES.items():
        draw = rng.uniform(lo, hi, n)
        plants[name] = draw * getattr(base, name) if relative else draw
    return plants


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
    good (s; the duration if never), and whether the run meets the bounds."""
    err = p - r[:, None]
    dt = np.diff(t)[:, None]
    iae = np.sum(0.5 * (np.abs(err[1:]) + np.abs(err[:-1])) * dt, axis=0)
    overshoot = np.maximum(err.max(axis=0), 0.0)
    settle = settle_time(t, p, r[:, None], BAND)
    late = t >= bounds.t_settle
    after_event = t >= bounds.t_event
    ok = (np.abs(err[late]).max(axis=0) <= bounds.band) & (overshoot <= bounds.overshoot)
    if after_event.any():
        ok &= np.abs(err[after_event]).max(axis=0) <= bounds.event_band
    return {"iae": iae, "overshoot": overshoot, "settle": settle, "ok": ok}


def study(scenario: Scenario, n: int, seed: int) -> dict:
    """Both controllers on the same N plants: per-run metrics, summary statistics, win rate."""
    if scenario.name not in BOUNDS:
        raise ValueError(f"no Monte Carlo bounds for scenario {scenario.name!r}; known: "
                         f"{', '.join(sorted(BOUNDS))}")
    bounds = BOUNDS[scenario.name]
    plants = draw_plants(n, seed)
    runs = {c: metrics(*run_batch(scenario, plants, c), bounds) for c in CONTROLLERS}
    summary = {}
    for c, m in runs.items():
        summary[c] = {"pass_rate": float(np.mean(m["ok"]))}
        for key in ("iae", "overshoot", "settle"):
            summary[c][key] = dict(zip((f"p{q}" for q in PERCENTILES),
                                       np.percentile(m[key], PERCENTILES).tolist(), strict=True))
    diff = runs["l1"]["iae"] - runs["pi"]["iae"]
    win = float(np.mean(diff < 0.0) + 0.5 * np.mean(diff == 0.0))
    return {"scenario": scenario.name, "runs": n, "seed": seed,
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
