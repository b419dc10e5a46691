"""``mpd-design-front``: sweep the L1 design family and draw its trade-off front.

Each design of the sweep is the base design (``--base``) with the ``--vary`` parameters set
to every combination of their values. Per design: the T6 and T7 margins of the linearised
loop (GM, PM, delay margin with τ_0 = 0, S_max) and the +20 bar step of paper_integrated
(settling time into ±1 bar, overshoot); with ``--disturbances`` also kick and loss (command
range, opening travel, peak error against the SIMC PI); with ``--envelope N`` the first N
Monte Carlo plants (``--seed``) in the linearised loop with τ_0 = 0 and τ_0 = τ(1 + e); with
``--pump-drop N`` the first N Monte Carlo plants on the pump drop against the PI.
Writes OUT/results.json, OUT/results.csv (commit, machine and date inside) and
OUT/front.png (S_max against delay margin and step time, the marked designs starred).
The default sweep (k over 5 values around the default design, 2000 frequencies) takes a few
minutes on one core.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mpd_l1_controller.designs import DEFAULT_DESIGN, DESIGNS

from ..design.front import (
    TARGETS,
    evaluate,
    front,
    grid,
    misses,
    pi_peaks,
    plot,
    pump_drop_metrics,
    write_results,
)
from ..montecarlo.study import draw_plants
from ..provenance import provenance
from .pipes import pipe_safe

#: designs by name for --base and --mark: the named designs (mpd_l1_controller.designs)
NAMED: dict[str, dict[str, object]] = {name: dict(d.values) for name, d in DESIGNS.items()}
#: the quick default sweep: the loop gain k around the default's
DEFAULT_VARY = {"k": sorted([-0.05, DEFAULT_DESIGN["k"], -0.075, -0.09, -0.115])}


def _vary(text: str) -> tuple[str, list[float]]:
    name, sep, values = text.partition("=")
    try:
        numbers = [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        numbers = []
    if not sep or not name.strip() or not numbers:
        raise argparse.ArgumentTypeError(
            f"expected PARAM=V1,V2,... (numbers), got {text!r}")
    return name.strip(), numbers


def _design(text: str) -> dict[str, object]:
    if text in NAMED:
        return dict(NAMED[text])
    try:
        design = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is neither a design name "
                                         f"({', '.join(NAMED)}) nor JSON: {exc}") from None
    if not isinstance(design, dict):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a JSON object of controller "
                                         "parameters")
    return design


def _row(label: str, fig: dict) -> str:
    return (f"{label:28s} T6 GM {fig['t6_gm_db']:5.2f} dB PM {fig['t6_pm_deg']:5.1f}° "
            f"DM {fig['t6_delay_margin']:5.2f} s S {fig['t6_s_max']:4.2f} | T7 GM "
            f"{fig['t7_gm_db']:5.2f} PM {fig['t7_pm_deg']:5.1f} S {fig['t7_s_max']:4.2f} | "
            f"step {fig['step_settle']:5.2f} s, {fig['step_overshoot']:.2f} bar"
            + (f" | pump drop pass {100 * fig['pump_drop_pass']:.1f} %, wins IAE "
               f"{100 * fig['pump_drop_win']:.1f} % ({100 * fig['pump_drop_win_event']:.1f} % "
               "from the drop)" if "pump_drop_win" in fig else ""))


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-design-front", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", type=_design, default=dict(DEFAULT_DESIGN),
                        metavar="NAME|JSON",
                        help=f"design the sweep varies: a name ({', '.join(NAMED)}) or JSON "
                             "controller parameters over the L1Params defaults (default: "
                             "default)")
    parser.add_argument("--vary", type=_vary, action="append", default=[],
                        metavar="PARAM=V1,V2,...",
                        help="a controller parameter and its values (repeatable; the sweep "
                             "is every combination); default: k="
                             + ",".join(f"{v:g}" for v in DEFAULT_VARY["k"]))
    parser.add_argument("--mark", type=_design, action="append", default=[],
                        metavar="NAME|JSON",
                        help="also evaluate this design and star it in the figure "
                             "(repeatable; default: default and aggressive_9)")
    parser.add_argument("--points", type=int, default=2000,
                        help="frequencies of the linearised loop, 0.01-1 Hz (default 2000)")
    parser.add_argument("--disturbances", action="store_true",
                        help="also run kick and loss (two 250 s offline runs per design)")
    parser.add_argument("--envelope", type=int, default=0, metavar="N",
                        help="also the first N Monte Carlo plants in the linearised loop "
                             "(about 0.3 s per plant and delay case; default 0: off)")
    parser.add_argument("--pump-drop", type=int, default=0, metavar="N",
                        help="also the first N Monte Carlo plants of --seed on the pump drop, "
                             "run as mpd-montecarlo runs them, against the PI: pass rate and "
                             "IAE win rate (default 0: off)")
    parser.add_argument("--seed", type=int, default=1, help="Monte Carlo seed (default 1)")
    parser.add_argument("--out", type=Path, default=Path("runs/design_front"),
                        help="output directory (default runs/design_front)")
    args = parser.parse_args(argv)
    if args.points < 2 or args.envelope < 0 or args.pump_drop < 0:
        parser.error("--points must be at least 2, --envelope and --pump-drop at least 0")
    ranges = dict(args.vary) if args.vary else DEFAULT_VARY
    marks = args.mark or [NAMED["default"], NAMED["aggressive_9"]]
    labels = [next((n for n, d in NAMED.items() if d == m), json.dumps(m)) for m in marks]
    designs = [*grid(args.base, ranges), *marks]
    plants = None
    if args.envelope:
        from ..design.front import envelope_plants

        plants = envelope_plants(args.envelope, args.seed)
    start = time.monotonic()
    try:
        pi = pi_peaks() if args.disturbances else None
        drop = None
        if args.pump_drop:
            drop_plants = draw_plants(args.pump_drop, args.seed)
            drop = (drop_plants, pump_drop_metrics({"controller_type": "pi"}, drop_plants))
        records = []
        for i, design in enumerate(designs):
            fig = evaluate(design, args.points, args.disturbances, plants, drop)
            records.append({"design": design, **fig, "misses": misses(fig, pi)})
            label = labels[i - len(designs) + len(marks)] if i >= len(designs) - len(marks) \
                else ", ".join(f"{k} {design[k]:g}" for k in ranges)
            print(_row(label, fig), flush=True)
    except (KeyError, ValueError, OSError) as exc:
        print(f"mpd-design-front: error: {exc}", file=sys.stderr)
        return 2
    on_front = front(records)
    meta = {**provenance(), "base": args.base, "vary": ranges, "points": args.points,
            "disturbances": args.disturbances, "envelope_plants": args.envelope,
            "pump_drop_plants": args.pump_drop,
            "seed": args.seed, "pi_peak_error": pi, "front": on_front,
            "marked": dict(zip(labels, range(len(designs) - len(marks), len(designs)),
                               strict=True)),
            "targets": [t.text for t in TARGETS], "seconds": round(time.monotonic() - start, 1)}
    js, cs = write_results(args.out, records, meta)
    plot(args.out / "front.png", records,
         [(len(designs) - len(marks) + j, label) for j, label in enumerate(labels)])
    print(f"{len(records)} designs, {len(on_front)} on the front; wrote {js}, {cs}, "
          f"{args.out / 'front.png'}")
    for label, rec in zip(labels, records[len(designs) - len(marks):], strict=True):
        print(f"{label}: " + ("meets every target evaluated" if not rec["misses"]
                              else "misses " + "; ".join(rec["misses"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
