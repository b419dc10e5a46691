"""The named L1 designs: one table, name -> (description, values), and how a run's controller
values are resolved from it.

This table is the one place of the rig's L1 gains: :class:`~mpd_l1_controller.params.L1Params`
takes its defaults from the ``default`` entry, ``config/controller.yaml`` lists none of
them (a test holds it to that), and the tests import the table. Each design gives every parameter of
:data:`DESIGN_KEYS`, so that it does not move when the defaults do (docs/model.md, 'The
default design'). To add a design, add one entry to :data:`DESIGNS`.

A run's design is the parameter ``design`` (read-only: chosen at start). Its values are the
base of the controller's: a value given explicitly (a parameter file, a scenario's initial
section, ``--set`` or ``-p``) is taken over the design's, whatever its layer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

#: the parameters a named design sets (the rest of L1Params, bounds and limits, is shared)
DESIGN_KEYS = ("a_m", "k", "gamma_omega", "gamma_sigma", "a_r", "lead_tau",
               "design_actuator_zeta", "predictor_input", "predictor_gain",
               "hold_omega_limited", "input_scaling")

#: the paper's structure as printed, with the gains this rig shipped before its lead designs:
#: the command u_c in (10)-(12), D(s) = 1/s, no predictor error feedback, the opening as
#: input, and a set-point prefilter a_r = -0.2 (a_r = 0 gives the paper's k_g r); the unit
#: tests of eqs. (10)-(12) as printed use it
PAPER_DESIGN = {"a_m": -0.15, "k": -0.0775, "gamma_omega": 1.157, "gamma_sigma": 1.5,
                "a_r": -0.2, "lead_tau": 0.0, "design_actuator_zeta": 0.7,
                "predictor_input": "command", "predictor_gain": 0.0,
                "hold_omega_limited": False, "input_scaling": "opening"}
#: a 0.7 s lead on the opening with k = -0.1 (the default before the scaled input): it moves
#: the choke less on a kick (0.36-0.70 against a full stroke) but does not meet condition (9)
#: (||G||·L = 1.40) nor the Monte Carlo pass target
GENTLE_DESIGN = {"a_m": -0.15, "k": -0.1, "gamma_omega": 4.63, "gamma_sigma": 1.5,
                 "a_r": -0.25, "lead_tau": 0.7, "design_actuator_zeta": 0.7,
                 "predictor_input": "actuator_model", "predictor_gain": 0.1,
                 "hold_omega_limited": False, "input_scaling": "opening"}
#: the best design of the search over lead_tau, k, a_m, a_r, predictor_gain,
#: design_actuator_zeta, gamma_omega and gamma_sigma (perf/search_l1_designs.py;
#: docs/model.md, 'Condition (9)'): it meets (9) over the envelope with the well's actuator
#: (not with the plant's ζ above about 0.84), the step and the Monte Carlo targets, and misses
#: the kick and loss targets of the adaptation
SEARCH_9 = GENTLE_DESIGN | {"a_m": -0.27, "k": -0.24, "gamma_omega": 9.4, "gamma_sigma": 2.5,
                            "a_r": -0.32, "lead_tau": 0.3, "predictor_gain": 0.37,
                            "design_actuator_zeta": 0.53}
#: (9) judged also at the Monte Carlo's actuator damping: the scaled input with the hold, from
#: search_l1_designs.py --scaled --damping --hold, refined by --polish (docs/model.md, 'The
#: scaled input'). It meets (9) at ζ 0.5-1.0 (0.996 at worst), the step, the adaptation and
#: the delay targets, and passes 98.5 % of the Monte Carlo's paper_integrated plants
SCALED_9 = GENTLE_DESIGN | {"input_scaling": "sqrt_dp", "hold_omega_limited": True,
                            "lead_tau": 0.324, "k": -0.169, "a_m": -0.24, "a_r": -0.396,
                            "predictor_gain": 0.409, "design_actuator_zeta": 0.628,
                            "gamma_omega": 8.38, "gamma_sigma": 3.21}
#: SCALED_9 with Γ_ω = 13: condition (9) over the envelope and 99.4 % of those plants, at
#: the cost of small stability margins (T6: GM 3.7 dB, PM 25°, delay margin 0.48 s) and a
#: choke that strokes fully on a kick
AGGRESSIVE_9 = SCALED_9 | {"gamma_omega": 13.0}
#: the rig's default (docs/model.md, 'The default design'; ``mpd-design-front`` draws the
#: trade-off): SCALED_9's structure with the loop gain k lowered to −0.065 (T6 delay margin
#: 2.6 s with τ_0 = 0), a shorter lead (0.2 s) for the phase margin at T7's U-tube mode
#: (0.047 Hz), a design actuator damping of 0.4 (the well's is 0.7, the Monte Carlo draws
#: 0.5-1.0) so that the lead's inverse of F(s) leans to the least damped actuators, a slower
#: reference model (a_m −0.12) and set-point trajectory (a_r −0.2), and a fast predictor
#: (k_sp 7 1/s) that keeps the command off the closed choke when an influx starts or stops.
#: It does not meet condition (9)
DEFAULT_DESIGN = SCALED_9 | {"k": -0.065, "lead_tau": 0.2, "a_m": -0.12, "predictor_gain": 7.0,
                             "a_r": -0.2, "design_actuator_zeta": 0.4, "gamma_omega": 13.0,
                             "gamma_sigma": 8.0}


#: a design's stance on condition (9) over the plant envelope (``mpd-l1-check``'s check with
#: L = max |θ| of the plant; ``test/test_condition_9.py`` holds each design to its own):
NINE_HOLDS = "holds"  #: required, and holds at the well's and the Monte Carlo's dampings
NINE_WELL = "holds with the well's actuator"  #: required; not at every Monte Carlo damping
NINE_NOT_REQUIRED = "not required"  #: the design rests on its margins; (9) does not hold


@dataclass(frozen=True)
class Design:
    """A named design: what it is, in one line, its values over :data:`DESIGN_KEYS`, and
    condition (9) over the plant envelope for it (:data:`NINE_HOLDS`, :data:`NINE_WELL` or
    :data:`NINE_NOT_REQUIRED`)."""

    description: str
    values: Mapping[str, object]
    condition_9: str


DEFAULT = "default"  #: the name of the design a run has unless it names another
DESIGNS = {
    DEFAULT: Design("the rig's default: the margins first (T6/T7 S_max < 2, PM > 35 deg, "
                    "delay margin > 1 s with tau_0 = 0); does not meet condition (9)",
                    DEFAULT_DESIGN, NINE_NOT_REQUIRED),
    "aggressive_9": Design("scaled_9 with Gamma_omega = 13: meets condition (9) over the "
                           "plant envelope at any cost: small margins (T6 GM 3.7 dB, PM 25 "
                           "deg, delay margin 0.48 s), strokes the choke fully on a kick",
                           AGGRESSIVE_9, NINE_HOLDS),
    "gentle": Design("the opening as input, a 0.7 s lead with k = -0.1: moves the choke less "
                     "on a kick; does not meet condition (9)", GENTLE_DESIGN, NINE_NOT_REQUIRED),
    "paper": Design("the paper's structure as printed (u_c in (10)-(12), D(s) = 1/s, no "
                    "predictor error feedback) with a set-point prefilter a_r = -0.2",
                    PAPER_DESIGN, NINE_NOT_REQUIRED),
    "scaled_9": Design("the scaled input with the hold, searched to meet (9) at the Monte "
                       "Carlo's actuator damping (Gamma_omega = 8.38)", SCALED_9, NINE_HOLDS),
    "search_9": Design("the opening as input, searched to meet (9) with the well's actuator; "
                       "misses the kick and loss adaptation targets", SEARCH_9, NINE_WELL),
}


def design_values(name: str) -> dict[str, object]:
    """The values of the design ``name`` (ValueError naming the designs if there is none)."""
    if name not in DESIGNS:
        raise ValueError(f"unknown design {name!r}; the designs are: {', '.join(DESIGNS)} "
                         "(--design list)")
    return dict(DESIGNS[name].values)


def listing() -> str:
    """One line per design: its name and description (``--design list``)."""
    width = max(len(n) for n in DESIGNS)
    return "\n".join(f"{name:{width}s}  {d.description}" for name, d in DESIGNS.items())


def with_design(values: Mapping[str, object]) -> dict[str, object]:
    """``values`` over the values of the design they name (``design``, else the default)."""
    values = dict(values)
    name = values.setdefault("design", DEFAULT)
    return design_values(str(name)) | values


@dataclass(frozen=True)
class Resolution:
    """A run's controller values and, for each, where it came from."""

    design: str  #: the design's name
    values: dict[str, object]  #: the design's values under every explicit one
    sources: dict[str, str]  #: parameter -> its source: a layer's name or "design NAME"

    def report(self, brief: Sequence[str] = ()) -> str:
        """The values grouped by source, the design's first (a start log); the values of the
        sources ``brief`` are counted, not listed."""
        lines = [f"controller design {self.design} (from {self.sources['design']})"]
        groups: dict[str, list[str]] = {}
        for name, value in self.values.items():
            if name != "design":
                groups.setdefault(self.sources[name], []).append(f"{name} {value}")
        own = f"design {self.design}"
        for source in sorted(groups, key=lambda s: s != own):
            shown = (f"{len(groups[source])} more parameters" if source in brief
                     else ", ".join(groups[source]))
            lines.append(f"  from {source}: {shown}")
        return "\n".join(lines)


def resolve(layers: Sequence[tuple[str, Mapping[str, object]]],
            design_from: Sequence[str] | None = None) -> Resolution:
    """Merge ``layers`` of (source, values), lowest precedence first, over the design named by
    the first of the sources ``design_from`` (default: the layers, highest first) that names
    one, else the default. Only the design's values and those the layers give are kept."""
    merged: dict[str, object] = {}
    sources: dict[str, str] = {}
    for source, values in layers:
        for name, value in values.items():
            merged[name] = value
            sources[name] = source
    named = dict(layers)
    order = design_from if design_from is not None else [s for s, _ in reversed(layers)]
    source = next((s for s in order if "design" in named.get(s, {})), None)
    merged["design"] = named[source]["design"] if source else DEFAULT
    sources["design"] = source or "the default"
    values = with_design(merged)
    design = str(values["design"])
    for name in values:
        sources.setdefault(name, f"design {design}")
    return Resolution(design, values, sources)
