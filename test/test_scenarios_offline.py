"""The benchmark-style scenarios run offline with the shipped gains: what a rig team expects."""

import numpy as np
import pytest
from mpd_common.units import m3s_to_lpm
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario


@pytest.mark.slow
@pytest.mark.parametrize("name, max_error", [
    ("flow_ramps", 1.5), ("connection", 1.5), ("pump_shutdown", 2.5), ("kick", 2.5),
    ("loss", 2.5)])
def test_disturbances_are_rejected(name, max_error, offline):
    d = offline.run(name)
    e = d["p_bit"] - d["r"]
    assert np.max(np.abs(e)) < max_error
    assert abs(e[-1]) < 0.05
    assert np.all((d["u_c"] >= 0.0) & (d["u_c"] <= 1.0))


@pytest.mark.slow
def test_connection_loses_flow_and_telemetry_and_recovers(offline):
    d = offline.run("connection")
    off = (d["t"] > 135.0) & (d["t"] < 245.0)
    assert np.all(d["q_pump"][off] == 0.0)
    # no float valve is modelled: the drill string U-tubes back slightly while the pumps are off
    assert np.all(np.abs(m3s_to_lpm(d["q_bit"][off])) < 150.0)
    assert abs(m3s_to_lpm(d["q_bit"][off][-1])) < 30.0
    assert d["q_pump"][-1] == pytest.approx(0.01)


@pytest.mark.slow
def test_setpoint_steps_each_settle_within_their_window(offline):
    d = offline.run("setpoint_steps")
    t, p, r = d["t"], d["p_bit"], d["r"]
    for start in range(100, 700, 100):
        window = (t >= start + 60.0) & (t < start + 100.0)
        assert np.max(np.abs(p[window] - r[window])) < 0.1, start


@pytest.mark.slow
def test_mud_density_change_is_absorbed_with_telemetry(offline):
    d = offline.run("mud_density_change")
    late = d["t"] >= 350.0
    assert np.max(np.abs(d["p_bit"][late] - 330.0)) < 0.1
    # the estimator trusts the old rho_d: the telemetry correction carries the +9.8 bar
    assert d["p_bit_correction"][-1] == pytest.approx(9.8, abs=0.1)


def test_halving_the_plant_step_changes_the_closed_loop_by_less_than_a_microbar(offline):
    # RK4 at 10 ms is converged for the closed loop too (measured: 2.5e-7 bar); substeps does
    # take effect (a change above zero)
    base = offline.run("paper_integrated")["p_bit"]
    halved = simulate(get_scenario("paper_integrated"), {"plant": {"substeps": 2}}).data["p_bit"]
    assert 0.0 < np.max(np.abs(halved - base)) < 1e-6
