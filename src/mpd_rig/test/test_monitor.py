"""The monitor's r for the progress line without a controller state: the scenario's, the
well's and the events'."""

from mpd_common.ros.time import to_time_msg
from mpd_common.well import default_well_file, load_well
from mpd_interfaces.msg import ScenarioEvent
from mpd_rig.observers.follower import SetPoint


def test_r_follows_the_scenario_then_the_relayed_events(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("name: s\nduration: 30.0\ninitial:\n  controller: {r: 320.0}\n"
                        "events:\n  - {t: 10.0, node: controller, parameter: r, value: 330.0}\n"
                        "  - {t: 12.0, node: plant, parameter: q_pump, value: 0.01}\n")
    r = SetPoint(scenario)
    assert [r.at(t) for t in (0.0, 9.99, 10.0, 25.0)] == [320.0, 320.0, 330.0, 330.0]
    # a relayed event: at its stamp_apply, else when the plant took it (its header stamp)
    at = ScenarioEvent(node="controller", parameter="r", value="335.0",
                       stamp_apply=to_time_msg(20.0))
    now = ScenarioEvent(node="controller", parameter="r", value="345")
    now.header.stamp = to_time_msg(15.0)
    r.on_event(at)
    r.on_event(now)
    for ignored in (ScenarioEvent(node="estimator", parameter="r", value="1.0"),
                    ScenarioEvent(node="controller", parameter="r", value="high"),
                    ScenarioEvent(node="controller", parameter="r", value="[1"),
                    ScenarioEvent(node="controller", parameter="r", value=".nan")):
        r.on_event(ignored)
    assert [r.at(t) for t in (9.0, 14.9, 15.0, 19.9, 20.0)] == [320.0, 330.0, 345.0, 345.0,
                                                                 335.0]


def test_without_a_scenario_r_is_the_wells(tmp_path):
    assert SetPoint().at(5.0) == load_well(default_well_file())["operating_point.r"]
    well = tmp_path / "well.yaml"
    well.write_text(default_well_file().read_text().replace("r: 340.0", "r: 333.0"))
    assert SetPoint(well=well).at(0.0) == 333.0
    flat = tmp_path / "flat.yaml"
    flat.write_text("name: flat\nduration: 5.0\n")
    assert SetPoint(flat, well).at(0.0) == 333.0
