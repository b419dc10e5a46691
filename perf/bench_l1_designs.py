"""Figures: L1 designs side by side against condition (9)'s targets (quality, not speed).

For each design (controller parameters over the shipped ones): the worst ||G||_L1·L of
condition (9) over the plant envelope (``mpd-l1-check``'s; L = max |θ| there), the nominal
``paper_integrated`` step (settling time into ±1 bar of 340, as everywhere
``mpd_rig.analysis.kpi``'s;
overshoot), the dominant
pole of the linearised sampled loop with no delay, with the 1 s delay and τ_0 = 0, and with
τ_0 = 0.9 s, and the Monte Carlo pass rate and IAE win rate against the SIMC PI on
``paper_integrated`` and ``paper_pump_drop`` (``mpd_rig.montecarlo.study``, seed 1, ``--runs``
plants; the PI runs once per scenario). Targets: (9) < 1, ±1 bar by 15 s,
overshoot ≤ 0.5 bar, |z| > 1 with the unmodified delay only, pass ≥ 99 % / ≥ 95 %, win ≥ 50 %
/ ≥ 90 %; and the adaptation's (item 1): the lumped estimate θ̂p̄ + σ̂ across a kick and a
loss within 20 % of eq. (7), ω̂ 10 % of the way to a plugged choke's gain in 120 s.
``--grid`` adds every combination of ``--lead`` and ``--k`` (``--scaled``: with
``input_scaling: sqrt_dp``), ``--design JSON`` a design of your own (parameters over the
defaults), ``--only-given`` leaves out the named designs.

``bash scripts/bench.sh --only designs`` (about 10 s per design at 200 plants).
"""

from __future__ import annotations

import itertools
import json

import numpy as np
from benchlib import emit, figure, log, parser
from mpd_l1_controller.designs import GENTLE_DESIGN, PAPER_DESIGN, SCALED_9, SEARCH_9

#: named designs: the default, the one before it, the paper's structure, and the closest ones
#: that meet (9); each complete over GENTLE_DESIGN (gentle), so that the
#: rows do not move with the defaults
G = GENTLE_DESIGN
DESIGNS: dict[str, dict[str, object]] = {
    "default": {},
    "gentle": G,
    "paper": PAPER_DESIGN,
    # the actuator model without a lead
    "no_lead": G | {"lead_tau": 0.0, "k": -0.0775, "a_r": -0.2},
    "paper_lead_9": PAPER_DESIGN | {"lead_tau": 0.3, "k": -0.163},
    "lead_0.3_k_-0.18": G | {"lead_tau": 0.3, "k": -0.18},
    "lead_0.4_k_-0.18": G | {"lead_tau": 0.4, "k": -0.18},
    "lead_0.5_k_-0.2": G | {"lead_tau": 0.5, "k": -0.2},
    # the best of search_l1_designs.py (docs/model.md, 'Condition (9)'), without and with the
    # hold of ω̂ after a limited command
    "search_9": SEARCH_9,
    "search_9_hold": SEARCH_9 | {"hold_omega_limited": True},
    # the scaled input v = z_c sqrt(dp/dp_ref) (docs/model.md, 'The scaled input'): with the
    # gentle gains, with the gain (9) asks for, and that with the hold and a faster σ̂
    "sqrt_dp": G | {"input_scaling": "sqrt_dp"},
    "sqrt_dp_lead_0.4_k_-0.15": G | {"input_scaling": "sqrt_dp", "lead_tau": 0.4, "k": -0.15},
    "sqrt_dp_lead_0.4_k_-0.15_hold": G | {"input_scaling": "sqrt_dp", "lead_tau": 0.4,
                                          "k": -0.15, "gamma_omega": 2.0, "gamma_sigma": 3.0,
                                          "hold_omega_limited": True},
    # the best of search_l1_designs.py --scaled --damping --hold; the default is it with Γ_ω 13
    "scaled_9": SCALED_9,
}
SCENARIOS = ("paper_integrated", "paper_pump_drop")


def adaptation_figures(design: dict) -> dict[str, float]:
    """The adaptation targets (:mod:`mpd_rig.design.adaptation`): the lumped
    estimate's ratio to eq. (7) across a kick and a loss, ω̂'s way to a plugged choke's gain,
    and the lowest and highest opening in the 15 s after the kick."""
    from mpd_rig.design.adaptation import plugging_fraction, reservoir_step

    kick, loss = reservoir_step("kick", design), reservoir_step("loss", design)
    return {"lumped_kick": kick.lumped_ratio, "lumped_loss": loss.lumped_ratio,
            "plugging": plugging_fraction(design), "kick_lowest": kick.lowest,
            "kick_highest": kick.highest}


class Judge:
    """Evaluates designs on one set of Monte Carlo plants (the PI's runs computed once)."""

    def __init__(self, runs: int) -> None:
        from mpd_rig.montecarlo.study import draw_plants

        self.plants = draw_plants(runs, seed=1, tau_0_error=(-0.1, -0.1))  # τ_0 = 0.9 τ
        self._pi: dict[str, np.ndarray] = {}
        self.last_ok = np.ones(runs, dtype=bool)  #: which plants the last L1 study passed

    def monte_carlo(self, name: str, design: dict) -> tuple[float, float]:
        """(pass rate, L1 IAE win rate) of the design on scenario ``name``, as
        ``mpd-montecarlo`` computes them (:func:`mpd_rig.montecarlo.study.study_result`)."""
        from mpd_rig.montecarlo.study import bounds_for, metrics, run_batch
        from mpd_rig.scenarios import get_scenario

        scenario, bounds = get_scenario(name), bounds_for(name)
        l1 = metrics(*run_batch(scenario, self.plants, "l1", {"controller": design}), bounds,
                     None)
        if name not in self._pi:
            self._pi[name] = metrics(*run_batch(scenario, self.plants, "pi"), bounds, None)
        self.last_ok = l1["ok"]
        diff = l1["iae"] - self._pi[name]["iae"]
        return float(np.mean(l1["ok"])), float(np.mean(diff < 0.0) + 0.5 * np.mean(diff == 0.0))

    def evaluate(self, design: dict) -> dict[str, float]:
        from mpd_l1_controller.runtime import ControllerRuntime
        from mpd_rig.analysis.linear_loop import loop_poles
        from mpd_rig.analysis.paper_claims import settle_time
        from mpd_rig.design.envelope import envelope_condition_9
        from mpd_rig.offline.simulation import simulate
        from mpd_rig.scenarios import get_scenario

        runtime = ControllerRuntime(design)
        p = runtime.controller.params
        _, points = envelope_condition_9(p)
        res = simulate(get_scenario("paper_integrated"), {"controller": design})
        t, e = res["t"], res["p_bit"] - res["r"]
        damped = [pt.product for zeta in (0.5, 1.0)
                  for pt in envelope_condition_9(p, actuator_zeta=zeta)[1]]
        out = {"c9": max(pt.product for pt in points),
               "c9_damping": max([pt.product for pt in points] + damped),
               "settle": float(settle_time(t, res["p_bit"], res["r"], 1.0)),
               "overshoot": float(max(e.max(), 0.0))}
        for key, tau, tau_0 in (("z_no_delay", 0.0, 0.0), ("z_delay", 1.0, 0.0),
                                ("z_delay_tau0", 1.0, 0.9)):
            out[key] = float(loop_poles(p.replace(tau_0=tau_0), tau, T=runtime.T).radius)
        out |= adaptation_figures(design)
        out["kick_travel"] = out["kick_highest"] - out["kick_lowest"]
        for name in SCENARIOS:
            out[f"pass_{name}"], out[f"win_{name}"] = self.monte_carlo(name, design)
            out |= self.failed_corner(name)
        return out

    def failed_corner(self, name: str) -> dict[str, float]:
        """Where the plants the last study failed lie: the lowest β_a (over nominal) and the
        highest actuator ζ among them (NaN if none failed)."""
        from mpd_rig.offline import nominal

        failed = ~self.last_ok
        beta = self.plants["beta_a"][failed] / nominal.plant_params().beta_a
        zeta = self.plants["actuator_zeta"][failed]
        return {f"failed_beta_min_{name}": float(beta.min()) if failed.any() else np.nan,
                f"failed_zeta_max_{name}": float(zeta.max()) if failed.any() else np.nan}


UNITS = {"c9": ("", "worst ||G||_L1·L over the plant envelope (target < 1)"),
         "c9_damping": ("", "the same, worst also with the plant's actuator at ζ 0.5 and 1.0 "
                        "(the Monte Carlo's range)"),
         "settle": ("s", "paper_integrated: settling into ±1 bar of 340 (target ≤ 15)"),
         "overshoot": ("bar", "paper_integrated (target ≤ 0.5)"),
         "z_no_delay": ("", "dominant |z|, no delay (< 1)"),
         "z_delay": ("", "dominant |z|, 1 s delay, τ_0 = 0 (> 1: the paper's instability)"),
         "z_delay_tau0": ("", "dominant |z|, 1 s delay, τ_0 = 0.9 s (< 1)"),
         "lumped_kick": ("", "θ̂p̄ + σ̂ over eq. (7) across the kick (target 0.8-1.2)"),
         "lumped_loss": ("", "θ̂p̄ + σ̂ over eq. (7) across the loss (target 0.8-1.2)"),
         "plugging": ("", "ω̂'s way to a plugged choke's gain in 120 s (target ≥ 0.1)"),
         "kick_lowest": ("", "lowest opening in the 15 s after the kick"),
         "kick_highest": ("", "highest opening in the 15 s after the kick"),
         "kick_travel": ("", "choke travel in the 15 s after the kick (1: closed to open)"),
         "pass_paper_integrated": ("", "Monte Carlo pass rate (target ≥ 0.99)"),
         "win_paper_integrated": ("", "L1 lower IAE than the SIMC PI (target ≥ 0.5)"),
         "pass_paper_pump_drop": ("", "Monte Carlo pass rate (target ≥ 0.95)"),
         "win_paper_pump_drop": ("", "L1 lower IAE than the SIMC PI (target ≥ 0.9)"),
         **{f"failed_beta_min_{n}": ("", f"{n}: lowest β_a / nominal among the failed plants")
            for n in SCENARIOS},
         **{f"failed_zeta_max_{n}": ("", f"{n}: highest actuator ζ among the failed plants")
            for n in SCENARIOS}}


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=200, help="Monte Carlo plants (200)")
    p.add_argument("--grid", action="store_true", help="also every --lead x --k design")
    p.add_argument("--lead", type=float, nargs="+", default=[0.3, 0.5, 0.7])
    p.add_argument("--k", type=float, nargs="+", default=[-0.1, -0.15, -0.2])
    p.add_argument("--scaled", action="store_true",
                   help="the --grid designs with input_scaling: sqrt_dp")
    p.add_argument("--design", action="append", default=[], metavar="JSON",
                   help="also this design: controller parameters over the defaults, e.g. "
                   "'{\"gamma_omega\": 14}' (repeatable)")
    p.add_argument("--only-given", action="store_true",
                   help="only the --design and --grid designs, not the named ones")
    args = p.parse_args()
    designs = {} if args.only_given else dict(DESIGNS)
    for text in args.design:
        try:
            design = json.loads(text)
        except json.JSONDecodeError as exc:
            p.error(f"--design {text!r}: not JSON: {exc}")
        if not isinstance(design, dict):
            p.error(f"--design {text!r}: expected a JSON object of controller parameters")
        designs[f"given_{'_'.join(f'{k}_{v}' for k, v in design.items())}"] = design
    if args.grid:
        for lead, k in itertools.product(args.lead, args.k):
            scaling = "sqrt_dp" if args.scaled else "opening"
            designs[f"{'sqrt_dp_' if args.scaled else ''}lead_{lead:g}_k_{k:g}"] = G | {
                "lead_tau": lead, "k": k, "input_scaling": scaling}
    judge = Judge(args.runs)
    figs: dict = {}
    for name, design in designs.items():
        log(f"designs: {name} {design}")
        for key, value in judge.evaluate(design).items():
            unit, note = UNITS[key]
            figure(figs, f"designs.{name}.{key}", value, unit, note)
    emit(figs, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
