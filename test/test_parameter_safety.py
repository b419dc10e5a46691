"""Parameter safety: every parameter is bounded, and sets that would break a core are refused
with the reason (nothing changes)."""

import pytest
from mpd_estimator.runtime import EstimatorRuntime
from mpd_l1_controller.runtime import ControllerRuntime
from mpd_plant_sim.runtime import PlantRuntime
from mpd_rig.scenarios import NODE_SPECS

RUNTIMES = {"plant": PlantRuntime, "estimator": EstimatorRuntime,
            "controller": ControllerRuntime}


@pytest.mark.parametrize("node", sorted(NODE_SPECS))
def test_every_numeric_parameter_has_a_range_and_every_text_one_choices(node):
    for spec in NODE_SPECS[node].values():
        if spec.type in (int, float):
            assert spec.min is not None and spec.max is not None, spec.name
        elif spec.type is str:
            assert spec.choices, spec.name


@pytest.mark.parametrize(("node", "name", "value", "reason"), [
    ("controller", "a_m", 0.0, "above its maximum"),
    ("controller", "a_m", 0.5, "above its maximum"),
    ("controller", "gamma_omega", -1.0, "below its minimum"),
    ("controller", "gamma_c", 0.004, "gamma_omega, gamma_theta, gamma_sigma"),
    ("controller", "k", 0.5, "above its maximum"),
    ("controller", "gamma_sigma", 5000.0, "make the sampled gradient law unstable"),
    ("controller", "gamma_theta", 0.02, "make the sampled gradient law unstable"),
    ("controller", "omega_max", -10.0, "omega bounds"),
    ("controller", "p_pore", 500.0, "is empty"),
    ("controller", "window_margin", 90.0, "is empty"),
    ("controller", "p_envelope_min", 50.0, "must be below"),
    ("controller", "control_period", 0.1, "read-only"),
    ("estimator", "gamma_1", 900.0, "unstable"),
    ("estimator", "k1", -1.0, "below its minimum"),
    ("estimator", "sample_time", 0.1, "read-only"),
    ("plant", "p_pore", 500.0, "must be below p_frac"),
    ("plant", "beta_a", -1.0, "below its minimum"),
    ("plant", "q_pump", float("nan"), "must be finite"),
])
def test_unsafe_sets_are_refused_with_the_reason_and_change_nothing(node, name, value, reason):
    rt = RUNTIMES[node]({"p_envelope_max": 40.0} if name == "p_envelope_min" else {})
    before = dict(rt.params.values)
    with pytest.raises((ValueError, KeyError), match=reason):
        rt.check_change(name, value)
    assert rt.params.values == before


@pytest.mark.parametrize("overrides", [{"control_period": 1.0}, {"control_period": 0.9}])
def test_a_control_period_the_adaptive_law_cannot_handle_is_refused(overrides):
    with pytest.raises(ValueError, match="unstable at T"):
        ControllerRuntime(overrides)
