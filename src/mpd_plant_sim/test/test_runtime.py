"""The plant runtime: validated live parameters, ramps, events."""

import pytest
from mpd_plant_sim.runtime import PlantRuntime


def run_until(rt, t_end, command=None):
    samples = []
    while rt.t < t_end - 1e-9:
        s = rt.begin_step()
        if command is not None:
            rt.command(command)
        samples.append(s)
        rt.end_step()
    return samples


def test_refused_change_leaves_everything_unchanged():
    rt = PlantRuntime()
    before = (rt.plant.params, rt.plant.inputs, dict(rt.params.values))
    for name, value, message in (("q_pump", 0.5, "above its maximum"),
                                 ("K_c", float("nan"), "finite"),
                                 ("dt", 0.02, "read-only"),
                                 ("qpump", 0.01, "unknown parameter")):
        with pytest.raises((ValueError, KeyError), match=message):
            rt.set_parameter(name, value)
    assert (rt.plant.params, rt.plant.inputs, dict(rt.params.values)) == before


def test_q_pump_ramps_linearly_over_the_ramp_time():
    rt = PlantRuntime()
    run_until(rt, 1.0)
    change = rt.set_parameter("q_pump", 0.004, ramp_time=2.0, source="test")
    assert change.old == 0.01 and change.new == 0.004 and change.ramp_time == 2.0
    samples = run_until(rt, 4.0)
    flows = {round(s.t, 2): s.topside.q_pump for s in samples}
    assert flows[1.0] == pytest.approx(0.01)
    assert flows[2.0] == pytest.approx(0.007)
    assert flows[3.0] == pytest.approx(0.004)
    assert flows[3.99] == pytest.approx(0.004)


def test_flow_ramp_time_parameter_applies_to_later_flow_changes():
    rt = PlantRuntime({"flow_ramp_time": 10.0})
    rt.set_parameter("q_back", 0.0)
    samples = run_until(rt, 5.0)
    assert samples[-1].topside.q_back == pytest.approx(0.003 * 0.5, abs=1e-5)


def test_scheduled_event_applies_at_the_first_sample_at_or_after_its_time():
    rt = PlantRuntime()
    rt.schedule.add(0.505, "plant", "q_res", 0.002, source="scenario")
    samples = run_until(rt, 1.0)
    applied = [(s.t, c) for s in samples for c in s.applied]
    assert len(applied) == 1
    t, change = applied[0]
    assert t == pytest.approx(0.51) and change.parameter == "q_res" and change.new == 0.002
    assert rt.plant.inputs.q_res == 0.002


def test_bad_scheduled_event_is_recorded_as_rejected():
    rt = PlantRuntime()
    rt.schedule.add(0.1, "plant", "q_pump", 5.0)
    samples = run_until(rt, 0.2)
    (change,) = [c for s in samples for c in s.applied]
    assert not change.accepted and change.new is None and "above its maximum" in change.reason
    assert rt.plant.inputs.q_pump == 0.01
