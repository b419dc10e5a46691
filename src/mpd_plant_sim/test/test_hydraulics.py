"""The plant model: orifice law, steady state, equilibrium, integration step, delay, telemetry."""

import math

import numpy as np
import pytest
from mpd_common.units import lpm_to_m3s
from mpd_plant_sim.delay import InputDelay
from mpd_plant_sim.hydraulics import choke_flow, p_bit_algebraic, steady_state
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant
from mpd_plant_sim.telemetry import MudPulseTelemetry

P = PlantParams()


def test_printed_choke_law_cannot_hold():
    # eq. (1e) as printed, q_choke = K_c z_c, needs z_c = 3.02 for 0.014 m³/s
    assert 0.014 / P.K_c == pytest.approx(3.024, abs=1e-3)


@pytest.mark.parametrize("q_lpm, z_expected", [(600, 0.358), (1000, 0.543), (250, 0.206)])
def test_orifice_steady_opening_matches_hand_values(q_lpm, z_expected):
    q = lpm_to_m3s(q_lpm)
    _, _, z_c = steady_state(320.0, q, Inputs(q_pump=q), P)
    assert z_c == pytest.approx(z_expected, abs=5e-4)


def test_steady_state_pressures_by_hand():
    p_pump, p_choke, z_c = steady_state(320.0, 0.01, Inputs(), P)
    rho_gh = 1250e-5 * 9.8 * 2000
    assert rho_gh == pytest.approx(245.0)
    assert p_choke == pytest.approx(320.0 - 20800 * 0.011 ** 2 - 245.0)  # 72.4832
    assert p_pump == pytest.approx(320.0 + 165000 * 0.01 ** 2 - 245.0)  # 91.5
    assert choke_flow(z_c, p_choke, P) == pytest.approx(0.014)
    assert p_bit_algebraic(p_pump, p_choke, 0.01, 0.001, P) == pytest.approx(320.0)


def test_no_equilibrium_outside_travel():
    with pytest.raises(ValueError, match="outside"):
        steady_state(330.0, lpm_to_m3s(2500), Inputs(q_pump=lpm_to_m3s(2500)), P)
    with pytest.raises(ValueError, match="below p_0"):
        steady_state(260.0, lpm_to_m3s(2500), Inputs(q_pump=lpm_to_m3s(2500)), P)


def test_choke_law_limits():
    assert choke_flow(0.5, 0.5, P) == 0.0  # below p_0: no reverse flow
    assert choke_flow(1.7, 82.0, P) == choke_flow(1.0, 82.0, P)  # opening clamped
    assert choke_flow(-0.2, 82.0, P) == 0.0
    # linearised near p_0: continuous at the switch
    from mpd_plant_sim.hydraulics import DP_LIN
    below = choke_flow(1.0, P.p_0 + DP_LIN * (1 - 1e-9), P)
    above = choke_flow(1.0, P.p_0 + DP_LIN * (1 + 1e-9), P)
    assert below == pytest.approx(above, rel=1e-6)


def test_initial_state_is_equilibrium():
    plant = Plant(P, Inputs())
    f = plant._derivative_function()
    x = plant._x
    derivs = f(*x, plant.u_c)
    assert max(abs(d) for d in derivs) < 1e-12
    for _ in range(3000):
        plant.step()
    assert plant.p_bit == pytest.approx(320.0, abs=1e-9)


def _trace(substeps, dt=0.01, seconds=40.0):
    plant = Plant(P, Inputs(), dt=dt, substeps=substeps)
    out = []
    for k in range(int(round(seconds / dt))):
        t = k * dt
        if k % int(round(0.05 / dt)) == 0:  # a choke manoeuvre: close, then reopen
            plant.set_command(0.0 if t < 10.0 else 0.25 + 0.1 * math.sin(t))
        out.append(plant.p_bit)
        plant.step()
    return np.array(out)


def test_halving_the_integration_step_changes_nothing_that_matters():
    base = _trace(1)
    assert np.ptp(base) > 10.0  # the manoeuvre moves the pressure a lot
    assert np.max(np.abs(_trace(2) - base)) < 0.01
    assert np.max(np.abs(_trace(4) - base)) < 0.01


def test_input_delay_holds_commands():
    d = InputDelay(1.0, 0.3)
    d.push(0.0, 0.5)
    d.push(0.5, 0.7)
    assert d.value(0.99) == 0.3
    assert d.value(1.0) == 0.5
    assert d.value(1.5) == 0.7
    with pytest.raises(ValueError):
        d.push(0.2, 0.1)
    with pytest.raises(ValueError):
        InputDelay(-1.0, 0.0)


def test_delayed_plant_waits_tau_before_moving():
    plant = Plant(P, Inputs(), tau=1.0)
    plant.set_command(0.0)
    for _ in range(100):
        plant.step()
    assert plant.opening == pytest.approx(plant.state.z_c)
    assert plant.opening == pytest.approx(0.35763914813970815)
    for _ in range(100):
        plant.step()
    assert plant.opening < 0.3


def test_telemetry_sample_and_hold_with_latency_and_loss():
    tel = MudPulseTelemetry(period=10.0, latency=3.0, min_flow=0.002)
    words = []
    for k in range(4001):
        t = k * 0.01
        q_pump = 0.0 if 21.0 <= t < 25.0 else 0.01
        words += tel.update(t, 300.0 + t, 0.01, q_pump)
    # samples at 0, 10, (20 lost in transit at 21), 30 (arrives 33), 40 (arrives 43, beyond)
    assert [w.sample_time for w in words] == pytest.approx([0.0, 10.0, 30.0])
    assert [w.arrival_time for w in words] == pytest.approx([3.0, 13.0, 33.0])
    assert words[1].p_bit == pytest.approx(310.0)
    assert tel.lost == 1
