"""Parameter specs, schedules and scenario parsing errors."""

import pytest
from mpd_common.changes import exception_reason
from mpd_common.parameters import ParamSpec, ParamTable
from mpd_common.scenario import ScenarioError, parse_scenario
from mpd_common.schedule import EventSchedule

SPECS = {"plant": {"q_pump": ParamSpec("q_pump", 0.01, "pump flow", "m^3/s", 0.0, 0.1),
                   "dt": ParamSpec("dt", 0.01, "sample", "s", 0.001, 0.1, read_only=True)}}


def test_spec_validation_reasons():
    spec = SPECS["plant"]["q_pump"]
    assert spec.validate(0) == 0.0 and isinstance(spec.validate(0), float)
    with pytest.raises(ValueError, match="above its maximum"):
        spec.validate(0.5)
    with pytest.raises(ValueError, match="finite"):
        spec.validate(float("nan"))
    with pytest.raises(ValueError, match="expects a number"):
        spec.validate("fast")
    with pytest.raises(ValueError, match="expects a number"):
        spec.validate(True)
    law = ParamSpec("law", "gradient", "law", choices=("gradient", "piecewise_constant"))
    with pytest.raises(ValueError, match="must be one of"):
        law.validate("euler")


def test_a_refusal_reason_keeps_the_quotes_of_the_value_it_names():
    law = ParamSpec("law", "gradient", "law", choices=("gradient", "piecewise_constant"))
    with pytest.raises(ValueError) as refused:
        law.validate("euler")
    assert exception_reason(refused.value).endswith("got 'euler'")
    assert exception_reason(KeyError("unknown parameter 'x'")) == "unknown parameter 'x'"


def test_table_read_only_and_unknown():
    table = ParamTable(SPECS["plant"].values(), {"dt": 0.02})
    assert table["dt"] == 0.02
    with pytest.raises(ValueError, match="read-only"):
        table.validated("dt", 0.05)
    with pytest.raises(KeyError, match="unknown parameter"):
        table.validated("q_pmp", 0.05)


def test_schedule_orders_and_refuses_past():
    s = EventSchedule()
    s.add(2.0, "plant", "q_pump", 0.004)
    s.add(1.0, "plant", "q_pump", 0.005)
    assert s.due(0.5) == []
    assert [e.t for e in s.due(2.0)] == [1.0, 2.0]
    with pytest.raises(ValueError, match="in the past"):
        s.add(1.0, "plant", "q_pump", 0.004, now=1.5)


GOOD = """
name: demo
duration: 10
initial:
  plant: {q_pump: 0.02}
events:
  - {t: 1.0, node: plant, parameter: q_pump, value: 0.004, ramp_time: 2}
"""


def test_parse_good_scenario():
    sc = parse_scenario(GOOD, "demo.yaml", SPECS)
    assert sc.initial == {"plant": {"q_pump": 0.02}}
    assert sc.events[0].ramp_time == 2.0


@pytest.mark.parametrize("text, message", [
    ("name: x\nduration: 1\nspeed: 3\n", r"demo.yaml:3: speed: unknown key"),
    ("name: x\nduration: -1\n", r"duration: must be positive"),
    ("name: x\nduration: 10\ninitial: {plant: {q_pump: 0.5}}\n", r"above its maximum"),
    ("name: x\nduration: 10\ninitial: {plant: {qpump: 0.5}}\n", r"unknown parameter 'qpump'"),
    ("name: x\nduration: 10\ninitial: {pump: {}}\n", r"unknown node"),
    ("name: x\nduration: 10\nevents:\n  - {t: 5, node: plant, parameter: q_pump, value: 0.01}\n"
     "  - {t: 2, node: plant, parameter: q_pump, value: 0.01}\n",
     r"demo.yaml:5: events\[1\].t: events out of order"),
    ("name: x\nduration: 10\nevents:\n  - {t: 5, node: plant, parameter: dt, value: 0.02}\n",
     r"read-only"),
    ("name: x\nduration: 10\nevents:\n  - {t: 5, node: plant, parameter: q_pump}\n",
     r"missing required key 'value'"),
    ("name: x\nduration: 10\nevents:\n  - {t: 50, node: plant, parameter: q_pump, value: 0}\n",
     r"outside the run"),
    ("name: [x\n", r"not valid YAML"),
    ("", r"empty scenario"),
])
def test_parse_errors_say_where_and_why(text, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(text, "demo.yaml", SPECS)
