"""The offline rig's parameter layers: the controller's named design under every explicit
value, and which design a run has."""

import dataclasses

import pytest
from mpd_common.scenario import ScenarioError, parse_scenario
from mpd_l1_controller.designs import DESIGN_KEYS, DESIGNS
from mpd_rig.offline.simulation import Rig
from mpd_rig.scenarios import NODE_SPECS

SCENARIO = parse_scenario("name: s\nduration: 1.0\ninitial:\n  controller: "
                          "{design: paper, tau_0: 0.4, k: -0.09}\n", specs=NODE_SPECS)


def design_part(rig):
    p = dataclasses.asdict(rig.controller.controller.params)
    return {n: p[n] for n in DESIGN_KEYS}


def test_the_scenarios_design_then_the_command_lines_then_set():
    rig = Rig(SCENARIO)
    assert design_part(rig) == DESIGNS["paper"].values | {"k": -0.09}
    assert rig.controller.params["design"] == "paper"
    assert rig.controller_resolution.sources["k"] == "scenario s"
    rig = Rig(SCENARIO, {"controller": {"design": "gentle"}})
    # the scenario's own values stay: a design gives only those it is not given
    assert design_part(rig) == DESIGNS["gentle"].values | {"k": -0.09}
    assert rig.controller.controller.params.tau_0 == 0.4
    rig = Rig(SCENARIO, {"controller": {"design": "gentle", "k": -0.2, "a_m": -0.3}})
    assert design_part(rig) == DESIGNS["gentle"].values | {"k": -0.2, "a_m": -0.3}
    assert rig.controller_resolution.sources["a_m"] == "command line"
    assert rig.controller_resolution.sources["gamma_omega"] == "design gentle"


def test_without_a_named_design_the_run_has_the_default():
    rig = Rig(dataclasses.replace(SCENARIO, initial={}))
    assert rig.controller.params["design"] == "default"
    assert design_part(rig) == DESIGNS["default"].values
    assert rig.controller_resolution.sources["design"] == "the default"


def test_a_scenario_cannot_change_the_design_during_a_run():
    text = ("name: s\nduration: 10.0\nevents:\n  - {t: 5.0, node: controller, parameter: "
            "design, value: gentle}\n")
    with pytest.raises(ScenarioError, match="design is read-only and cannot change during a run"):
        parse_scenario(text, specs=NODE_SPECS)
