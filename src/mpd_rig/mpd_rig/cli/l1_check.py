"""``mpd-l1-check``: the L1-norm condition (9) for a controller design and the plant envelope."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mpd_l1_controller.design_check import format_report
from mpd_l1_controller.designs import resolve
from mpd_l1_controller.runtime import ControllerRuntime

from ..analysis.linear_loop import loop_poles
from ..design.envelope import envelope_condition_9
from ..montecarlo.study import RANGES
from ..scenarios import config_dir, node_parameters
from .overrides import listed, parse_design
from .pipes import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-l1-check", description=__doc__)
    parser.add_argument("--params", type=Path,
                        help="controller parameter YAML (default: the shipped controller.yaml)")
    parser.add_argument("--design", type=parse_design, metavar="NAME",
                        help="named L1 design (default: the parameter file's, else default); "
                             "'list' describes them")
    args = parser.parse_args(argv)
    if listed(args):
        return 0
    path = args.params or config_dir() / "controller.yaml"
    try:
        given = node_parameters("controller", path) if path.exists() else {}
        command = {"design": args.design} if args.design else {}
        res = resolve([(str(path), given), ("command line", command)])
        runtime = ControllerRuntime(res.values)
    except (OSError, ValueError, KeyError) as exc:
        print(f"mpd-l1-check: error: {exc}", file=sys.stderr)
        return 2
    print(res.report(brief=(str(path),)))
    p = runtime.controller.params
    print(f"controller: a_m = {p.a_m}, k = {p.k}, Gamma = ({p.gamma_omega}, {p.gamma_theta}, "
          f"{p.gamma_sigma}) for (omega, theta, sigma), a_r = {p.a_r}, lead_tau = {p.lead_tau}, "
          f"law = {p.law}, input {p.input_scaling}, T = {runtime.T} s  "
          f"({path if path.exists() else 'defaults'})")
    print("\nWith the design bounds (omega_hat projection bounds, L = Theta of theta_hat):")
    print(format_report(runtime.design_check()))
    env, points = envelope_condition_9(p)
    print(f"\nPlant envelope (250-1000 l/min, 300-400 bar, beta_a and F_a +/-30 %, "
          f"{env.points} points): omega in [{env.omega_min:.2f}, {env.omega_max:.2f}]"
          f"{' per unit of v = z_c sqrt(dp/dp_ref)' if p.scaled else ''}, "
          f"theta in [{env.theta_min:.3f}, {env.theta_max:.3f}]")
    print(format_report(points))
    for zeta in RANGES["actuator_zeta"][:2]:
        _, at_zeta = envelope_condition_9(p, actuator_zeta=zeta)
        print(f"\nThe same envelope with the plant's actuator damped at zeta = {zeta} (the "
              f"Monte Carlo's range), C(s) built on that F(s):")
        print(format_report(at_zeta))
        points = points + at_zeta
    print("\nLinearised sampled loop at 340 bar, 600 l/min (plant, estimator, controller, "
          "T = 50 ms), its dominant pole:")
    for tau, tau_0 in ((0.0, 0.0), (1.0, 0.0), (1.0, 0.9)):
        poles = loop_poles(p.replace(tau_0=tau_0), tau, T=runtime.T)
        print(f"  input delay {tau:.1f} s, tau_0 = {tau_0:.1f} s: {poles}")
    if not all(pt.satisfied for pt in points):
        print("\nCondition (9) is sufficient only; where it is not met, stability rests on the "
              "simulated envelope (tests and Monte Carlo), not on Theorem 3.")
    elif not all(pt.satisfied for pt in runtime.design_check()):
        print(f"\nCondition (9) holds over the plant envelope with L = max |theta| of the plant "
              f"({env.theta_bound:.3f}), at every actuator damping above; with L = Theta = "
              f"{p.theta_bound:g}, the bound of theta_hat's projection set that Theorem 3 takes, "
              f"it does not (first table).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
