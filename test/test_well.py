"""config/well.yaml is the one source of the values the nodes share: offline and in ROS."""

import shutil

import numpy as np
import pytest
import yaml
from mpd_common.well import ENTRIES, WellError, default_well_file, load_well
from mpd_rig.cli.ros_client import ask
from mpd_rig.design import envelope as design
from mpd_rig.montecarlo.study import draw_plants
from mpd_rig.offline import nominal
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import config_dir, config_parameters
from rclpy.parameter_client import AsyncParameterClient

TIMEOUT = 30.0


def well_text(**changes: float) -> str:
    """The shipped well file with some entries (section__key=value) changed."""
    data = yaml.safe_load((config_dir() / "well.yaml").read_text())
    for key, value in changes.items():
        section, _, name = key.partition("__")
        if name:
            data[section][name] = value
        else:
            data[section] = value
    return yaml.safe_dump(data)


@pytest.fixture
def other_config(tmp_path, monkeypatch):
    """A copy of the config folder as MPD_CONFIG_DIR; returns its path."""
    target = tmp_path / "config"
    shutil.copytree(config_dir(), target)
    monkeypatch.setenv("MPD_CONFIG_DIR", str(target))
    return target


def test_the_shipped_well_has_every_entry():
    well = load_well(config_dir() / "well.yaml")
    assert set(well) == set(ENTRIES)
    assert well["drill_string.beta"] == 14000.0 and well["sample_time"] == 0.01


@pytest.mark.parametrize("text, expected", [
    ("drill_string: [1, 2]\n", "missing entry drill_string.beta"),
    ("- 1\n", "expected a mapping"),
    ("a: [unclosed\n", "cannot read the well file"),
])
def test_a_file_that_is_no_well_is_refused_with_the_reason(tmp_path, text, expected):
    path = tmp_path / "well.yaml"
    path.write_text(text)
    with pytest.raises(WellError, match=expected):
        load_well(path)


def test_every_problem_of_a_well_file_is_listed(tmp_path):
    path = tmp_path / "well.yaml"
    data = yaml.safe_load(well_text(drill_string__beta=float("nan"), h_bit="deep"))
    del data["annulus"]["F"]
    data["choke"]["colour"] = 1.0
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(WellError) as err:
        load_well(path)
    text = str(err.value)
    for what in ("drill_string.beta must be a finite number", "h_bit must be a finite number",
                 "missing entry annulus.F", "unknown entry choke.colour"):
        assert what in text, text


def test_one_well_changes_the_plant_the_estimator_and_the_controller(other_config):
    (other_config / "well.yaml").write_text(well_text(drill_string__beta=12000.0,
                                                      annulus__F=25000.0, sample_time=0.02,
                                                      window__p_frac=400.0))
    plant, est, ctl = (config_parameters(n) for n in ("plant", "estimator", "controller"))
    assert plant["beta_d"] == est["beta_d"] == 12000.0
    assert plant["F_a"] == 25000.0
    assert plant["dt"] == est["sample_time"] == ctl["input_period"] == 0.02
    assert plant["p_frac"] == ctl["p_frac"] == 400.0


def test_an_estimator_model_other_than_the_well_is_its_parameter_file(other_config):
    path = other_config / "estimator.yaml"
    path.write_text(path.read_text().replace("    k1:", "    beta_d: 12000.0\n    k1:"))
    assert config_parameters("estimator")["beta_d"] == 12000.0
    assert config_parameters("plant")["beta_d"] == 14000.0


def test_monte_carlo_and_the_design_start_from_the_configured_well(other_config):
    before_draw = draw_plants(50, seed=3)["F_a"]
    before_env = design.envelope(-0.15)
    before_step = design.pi_plant_step(seconds=200.0)
    (other_config / "well.yaml").write_text(well_text(annulus__F=26000.0, annulus__beta=10000.0))
    assert nominal.plant_params().F_a == 26000.0
    np.testing.assert_allclose(draw_plants(50, seed=3)["F_a"], before_draw * 26000.0 / 20800.0)
    after_env = design.envelope(-0.15)
    assert after_env.omega_max != before_env.omega_max
    assert design.pi_plant_step(seconds=200.0).gain != before_step.gain


def test_a_node_reads_the_well_file_and_logs_an_override(tmp_path, rig, ros):
    # the estimator's model differs from the well only where its parameter file says so,
    # and the node says so in its log
    well = tmp_path / "well.yaml"
    well.write_text(well_text(drill_string__volume=30.0))
    r = rig("nodes", params={"estimator": {"well_file": str(well), "beta_d": 12000.0},
                             "plant": {"well_file": str(well), "wait_for": "nobody",
                                       "start_timeout": 600.0}})
    r.start_node("estimator")
    r.start_node("plant")
    node, executor = ros
    values = {}
    for name in ("estimator", "plant"):
        client = AsyncParameterClient(node, name)
        assert client.wait_for_services(timeout_sec=TIMEOUT), name
        answer = ask(executor, lambda c=client: c.get_parameters(["beta_d", "V_d"]), TIMEOUT,
                     name)
        values[name] = [v.double_value for v in answer.values]
    assert values["estimator"] == [12000.0, 30.0]
    assert values["plant"] == [14000.0, 30.0]
    log = r.log("estimator")
    assert f"well file {well}" in log, log
    assert "beta_d = 12000.0 (parameter file or -p) overrides the well file's 14000.0" in log
    assert "V_d = " not in log


def test_a_node_given_a_broken_well_file_refuses_to_start(tmp_path, rig):
    well = tmp_path / "well.yaml"
    well.write_text(well_text(drill_string__beta="stiff"))
    r = rig(params={"estimator": {"well_file": str(well)}})
    r.start_node("estimator")
    assert r.wait("estimator", TIMEOUT) != 0
    assert "drill_string.beta must be a finite number" in r.log("estimator")


def test_a_node_started_without_a_well_file_shows_the_one_it_reads(rig, ros):
    # a bare `ros2 run mpd_plant_sim plant_node` (no well_file) and an explicit empty one
    r = rig()
    r.start("plant", [executable("plant_node"), "--ros-args", "-p", "wait_for:=nobody",
                      "-p", "start_timeout:=600.0"])
    r.start("estimator", [executable("estimator_node"), "--ros-args", "-p", "well_file:=''"])
    node, executor = ros
    for name in ("plant", "estimator"):
        client = AsyncParameterClient(node, name)
        assert client.wait_for_services(timeout_sec=TIMEOUT), name
        (value,) = ask(executor, lambda c=client: c.get_parameters(["well_file"]), TIMEOUT,
                       name).values
        assert value.string_value == str(default_well_file()), (name, value)
        assert f"well file {default_well_file()}" in r.log(name)
