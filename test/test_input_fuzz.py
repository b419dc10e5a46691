"""Property-based fuzzing of each runtime's input path: what the checks let through never makes
a core publish a non-finite or out-of-range value, and the checks refuse exactly what lies
outside the envelope (config defaults: pressures in [-5, 1000] bar, flows in [-0.002, 1] m³/s)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from mpd_estimator.runtime import EstimatorRuntime
from mpd_l1_controller.runtime import ControllerRuntime
from mpd_plant_sim.runtime import PlantRuntime

anything = st.floats(allow_nan=True, allow_infinity=True)
physical = st.floats(-1e6, 1e6)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(anything, anything, anything, anything, anything, anything),
                min_size=1, max_size=30))
def test_estimator_input_path_never_publishes_garbage(samples):
    rt = EstimatorRuntime()
    t = 0.0
    for p_pump, p_choke, q_pump, q_choke, q_back, z_c in samples:
        if rt.topside_problem(p_pump, p_choke, q_pump, q_choke, q_back, z_c):
            assert not (all(map(math.isfinite, (p_pump, p_choke, q_pump, q_choke, q_back)))
                        and min(p_pump, p_choke) >= -5.0 and max(p_pump, p_choke) <= 1000.0
                        and min(q_pump, q_choke, q_back) >= -0.002
                        and max(q_pump, q_choke, q_back) <= 1.0 and 0.0 <= z_c <= 1.0)
            continue  # refused (the node never passes it on)
        t += rt.T
        e = rt.process(t, p_pump, q_pump).estimate
        assert math.isfinite(e.p_bit) and math.isfinite(e.q_bit)
        p = rt.params
        assert p["q_bit_min"] - 1e-9 <= e.raw.q_bit_hat <= p["q_bit_max"] + 1e-9


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(anything, physical, st.floats(200.0, 450.0)), min_size=1,
                max_size=200))
def test_controller_input_path_keeps_the_command_an_opening(feedback):
    rt = ControllerRuntime()
    lo, hi = rt.params["u_min"], rt.params["u_max"]
    t = 0.0
    for p_fb in feedback:
        cmd = rt.process(t, p_fb, None, 0.3).command
        t += rt.T
        assert cmd is not None and math.isfinite(cmd.u_c) and lo <= cmd.u_c <= hi
        if rt.feedback_problem(p_fb):
            assert cmd.mode == 1 and math.isnan(cmd.p_fb)  # held, adaptation untouched


@settings(max_examples=100, deadline=None)
@given(st.lists(anything, min_size=1, max_size=50))
def test_plant_command_path_keeps_the_opening_in_range(commands):
    rt = PlantRuntime()
    for u in commands:
        if math.isfinite(u) and 0.0 <= u <= 1.0:  # the node refuses anything else
            rt.command(u)
        rt.begin_step()
        rt.end_step()
        assert 0.0 <= rt.plant.u_c <= 1.0
        assert all(math.isfinite(v) for v in rt.plant.topside())
