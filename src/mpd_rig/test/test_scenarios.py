"""The shipped parameter files and scenarios are valid and agree with the cores' defaults."""

import pytest
from mpd_l1_controller.designs import DESIGN_KEYS
from mpd_rig.scenarios import (
    NODE_SPECS,
    NODE_WELL,
    config_dir,
    config_parameters,
    get_scenario,
    node_parameters,
    scenario_names,
)


@pytest.mark.parametrize("node", sorted(NODE_SPECS))
def test_well_and_parameter_file_cover_every_parameter_with_its_default(node):
    # the shipped well is the paper's, as the cores' dataclass defaults are
    values = config_parameters(node)
    specs = NODE_SPECS[node]
    # the controller's file names no design and no design parameter: those come from the
    # named design (mpd_l1_controller.designs), the one place of the L1 gains
    named = {"design", *DESIGN_KEYS} if node == "controller" else set()
    assert set(values) == set(specs) - named
    for name in values:
        assert values[name] == specs[name].default, name
    assert "use_sim_time: true" in (config_dir() / f"{node}.yaml").read_text()


@pytest.mark.parametrize("node", sorted(NODE_SPECS))
def test_the_parameter_files_do_not_repeat_the_well(node):
    assert NODE_WELL[node], node
    assert not set(node_parameters(node)) & set(NODE_WELL[node])


def test_every_shipped_scenario_is_valid():
    names = scenario_names()
    assert len(names) >= 8
    for name in names:
        scenario = get_scenario(name)
        assert scenario.name == name
        assert scenario.description
