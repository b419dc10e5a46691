"""Figures: a global search for an L1 design meeting (9) and aggressive_9's targets.

Differential evolution (scipy) over lead_tau, k, a_m, a_r, predictor_gain,
design_actuator_zeta, gamma_omega and gamma_sigma (the other parameters as shipped). Each
design is scored in stages, the cheap ones first, and a stage is reached only when the ones
before it nearly pass:

1. condition (9) over the plant envelope (``mpd-l1-check``'s), < 1;
2. the linearised sampled loop stable without delay and with the compensated 1 s delay, and
   the nominal ``paper_integrated`` step (±1 bar by 14.8 s, overshoot ≤ 0.5 bar);
3. the adaptation (``mpd_rig.design.adaptation``): the lumped estimate across a kick and a loss
   within 12 % of eq. (7), ω̂ 12 % of the way to a plugged choke's gain in 120 s;
4. Monte Carlo pass and IAE win on ``--runs`` plants (seed 1, ``bench_l1_designs.Judge``).

The score is the sum of the weighted shortfalls (0: every target met with these margins).
It prints how many designs reached each stage, the range of the kick and loss ratios and the
choke's travel after the kick among the designs that met stages 1 and 2, and the best design
with its figures; ``--log`` keeps
every design as JSON lines. ``bash scripts/bench.sh --only search`` (about 15 minutes on one
core at the defaults; ``--hold`` searches with ``hold_omega_limited``, ``--scaled`` with
``input_scaling: sqrt_dp``, ``--damping`` judges (9) also at the Monte Carlo's actuator ζ;
``--polish N --start JSON`` refines a design by N Nelder-Mead evaluations of the same score
instead).
"""

from __future__ import annotations

import json
import math

from bench_l1_designs import Judge, adaptation_figures
from benchlib import emit, figure, log, parser

#: searched parameters and their ranges
SPACE = {"lead_tau": (0.1, 0.8), "k": (-0.35, -0.08), "a_m": (-0.35, -0.1),
         "a_r": (-0.5, -0.2), "predictor_gain": (0.0, 0.5),
         "design_actuator_zeta": (0.45, 0.8), "gamma_omega": (1.0, 12.0),
         "gamma_sigma": (0.5, 5.0)}


class Search:
    """The staged score of a design, and a record of every design scored."""

    def __init__(self, runs: int, extra: dict, log_path: str | None,
                 dampings: tuple[float | None, ...] = (None,)) -> None:
        self.judge = Judge(runs)
        self.extra = extra
        self.dampings = dampings  #: the plant actuator ζ at which (9) is judged (None: the well's)
        self.records: list[dict] = []
        self._log = open(log_path, "a") if log_path else None  # noqa: SIM115

    def design(self, x) -> dict:
        return {name: float(v) for name, v in zip(SPACE, x, strict=True)} | self.extra

    def score(self, x) -> float:
        from mpd_l1_controller.runtime import ControllerRuntime
        from mpd_rig.analysis.linear_loop import loop_poles
        from mpd_rig.analysis.paper_claims import settle_time
        from mpd_rig.design.envelope import envelope_condition_9
        from mpd_rig.offline.simulation import simulate
        from mpd_rig.scenarios import get_scenario

        d = self.design(x)
        rec: dict = {"design": d, "stage": 0}
        try:
            runtime = ControllerRuntime(d)
        except ValueError as e:  # refused at parameter set (e.g. the sampled-law bound)
            rec["refused"] = str(e)
            return self._done(rec, 50.0)
        p, T = runtime.controller.params, runtime.T
        c9 = max(pt.product for zeta in self.dampings
                 for pt in envelope_condition_9(p, actuator_zeta=zeta)[1])
        rec["c9"] = c9 = c9 if math.isfinite(c9) else 10.0
        if c9 >= 1.0:
            return self._done(rec, 10.0 + 5.0 * min(c9 - 1.0, 10.0))
        rec["stage"] = 1
        z0 = loop_poles(p.replace(tau_0=0.0), 0.0, T=T).radius
        z9 = loop_poles(p.replace(tau_0=0.9), 1.0, T=T).radius
        res = simulate(get_scenario("paper_integrated"), {"controller": d})
        settle = float(settle_time(res["t"], res["p_bit"], res["r"], 1.0))
        over = float(max((res["p_bit"] - res["r"]).max(), 0.0))
        rec.update(z_no_delay=z0, z_delay_tau0=z9, settle=settle, overshoot=over)
        val = (5e3 * (max(0.0, z0 - 0.9999) + max(0.0, z9 - 0.9999))
               + 2.0 * max(0.0, settle - 14.8) + max(0.0, over - 0.5))
        if val >= 3.0:
            return self._done(rec, val + 5.0)
        rec["stage"] = 2
        rec.update(adaptation_figures(d))
        kick, loss, plug = rec["lumped_kick"], rec["lumped_loss"], rec["plugging"]
        val += (3.0 * max(0.0, abs(kick - 1.0) - 0.12) + 3.0 * max(0.0, abs(loss - 1.0) - 0.12)
                + 10.0 * max(0.0, 0.12 - plug))
        if val >= 3.0:
            return self._done(rec, val)
        rec["stage"] = 3
        pass_i, win_i = self.judge.monte_carlo("paper_integrated", d)
        pass_p, win_p = self.judge.monte_carlo("paper_pump_drop", d)
        rec.update(pass_integrated=pass_i, win_integrated=win_i, pass_pump_drop=pass_p,
                   win_pump_drop=win_p)
        val += (10.0 * max(0.0, 0.99 - pass_i) + 10.0 * max(0.0, 0.95 - pass_p)
                + 2.0 * max(0.0, 0.5 - win_i) + 2.0 * max(0.0, 0.9 - win_p))
        return self._done(rec, val)

    def _done(self, rec: dict, val: float) -> float:
        rec["score"] = val
        self.records.append(rec)
        if self._log:
            self._log.write(json.dumps(rec) + "\n")
            self._log.flush()
        return val


def main() -> int:
    from scipy.optimize import differential_evolution, minimize

    p = parser(__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=100, help="Monte Carlo plants (100)")
    p.add_argument("--generations", type=int, default=8, help="DE generations (8)")
    p.add_argument("--seed", type=int, default=4, help="DE seed (4)")
    p.add_argument("--hold", action="store_true", help="search with hold_omega_limited")
    p.add_argument("--scaled", action="store_true",
                   help="search with input_scaling: sqrt_dp (docs/model.md, 'The scaled input')")
    p.add_argument("--damping", action="store_true",
                   help="judge (9) also with the plant's actuator at ζ 0.5 and 1.0 (the Monte "
                        "Carlo's range), not only the well's")
    p.add_argument("--polish", type=int, metavar="N",
                   help="instead of the global search, N Nelder-Mead evaluations from --start")
    p.add_argument("--start", default="{}", help="JSON design the search (one member of its "
                   "first generation) or the polish starts from; missing parameters as in "
                   "GENTLE_DESIGN")
    p.add_argument("--log", help="append every design scored to this JSON-lines file")
    args = p.parse_args()
    from mpd_l1_controller.params import GENTLE_DESIGN

    # the searched designs are complete over GENTLE_DESIGN (the opening, no hold), whatever
    # the defaults
    extra = GENTLE_DESIGN | {"hold_omega_limited": args.hold,
                             "input_scaling": "sqrt_dp" if args.scaled else "opening"}
    search = Search(args.runs, extra, args.log, (None, 0.5, 1.0) if args.damping else (None,))
    shipped = {name: GENTLE_DESIGN[name] for name in SPACE}
    start = shipped | {k: v for k, v in json.loads(args.start).items() if k in SPACE}
    x0 = list(start.values())
    if args.polish:
        simplex = [x0] + [[v * (1.03 if i == j else 1.0) for j, v in enumerate(x0)]
                          for i in range(len(x0))]  # 3 % along each parameter
        result = minimize(search.score, x0, method="Nelder-Mead", bounds=list(SPACE.values()),
                          options={"maxfev": args.polish, "initial_simplex": simplex})
    else:
        result = differential_evolution(search.score, list(SPACE.values()), seed=args.seed,
                                        maxiter=args.generations, popsize=8, polish=False,
                                        tol=0.0, init="sobol", x0=x0)
    recs = search.records
    figs: dict = {}
    figure(figs, "search.designs", len(recs), "", "designs scored")
    for stage, what in ((1, "met (9)"), (2, "also met the loop poles and the step"),
                        (3, "also came near the adaptation targets (score < 3) and went on "
                            "to the Monte Carlo")):
        figure(figs, f"search.stage_{stage}", sum(r["stage"] >= stage for r in recs), "",
               f"designs that {what}")
    adapted = [r for r in recs if r["stage"] >= 2]
    for key in ("lumped_kick", "lumped_loss", "plugging"):
        values = [r[key] for r in adapted]
        if values:
            figure(figs, f"search.{key}_range", f"{min(values):.3f} .. {max(values):.3f}", "",
                   "over the designs that met (9), the poles and the step")
    if adapted:
        figure(figs, "search.kick_highest_opening_min",
               min(r["kick_highest"] for r in adapted), "",
               "lowest over those designs of the highest opening after the kick (1: open)")
        figure(figs, "search.kick_both_limits",
               sum(r["kick_lowest"] == 0.0 and r["kick_highest"] == 1.0 for r in adapted), "",
               f"of {len(adapted)}: the choke closed and fully open after the kick")
    best = min(recs, key=lambda r: r["score"])
    figure(figs, "search.best_score", result.fun, "", "0: every target met with the margins")
    figure(figs, "search.best", json.dumps({k: round(v, 4) if isinstance(v, float) else v
                                            for k, v in best.items()}), "", "its figures")
    log(f"search: best {search.design(result.x)}")
    emit(figs, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
