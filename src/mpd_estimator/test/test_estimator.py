"""The estimator of eqs. (2)-(5) on known trajectories."""

import math

import numpy as np
import pytest
from mpd_estimator.estimator import BottomholeEstimator, check_stable, error_poles
from mpd_estimator.params import EstimatorParams
from mpd_estimator.runtime import EstimatorRuntime
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant


def test_default_gains_are_the_documented_bandwidth_design():
    designed = EstimatorParams.from_bandwidth(20.0, 10.0, zeta=0.7)
    default = EstimatorParams()
    for name in ("k1", "gamma_1", "k2", "gamma_2"):
        assert getattr(default, name) == pytest.approx(getattr(designed, name), rel=1e-3)


def test_sampled_error_loops_are_stable_and_near_continuous_design():
    p = EstimatorParams()
    loop1, loop2 = error_poles(p, 0.01)
    assert np.max(np.abs(loop1)) < 1.0 and np.max(np.abs(loop2)) < 1.0
    # the discrete poles map back to about ω = 20 and 10 rad/s
    assert np.abs(np.log(loop1[0]) / 0.01) == pytest.approx(20.0, rel=0.1)
    assert np.abs(np.log(loop2[0]) / 0.01) == pytest.approx(10.0, rel=0.1)


def test_unstable_gains_are_refused_with_reason():
    fast = EstimatorParams.from_bandwidth(400.0, 10.0)
    with pytest.raises(ValueError, match="loop 1 .* unstable at T = 0.01"):
        check_stable(fast, 0.01)
    check_stable(fast, 0.001)  # fine at a faster sample time


def _open_loop_trajectory(seconds=30.0):
    """The paper's plant under a choke slam shut at 1 s, then reopened to 0.25 at 15 s."""
    plant = Plant(PlantParams(), Inputs())
    rows = []
    for k in range(int(seconds / 0.01)):
        t = k * 0.01
        if k == 100:
            plant.set_command(0.0)
        if k == 1500:
            plant.set_command(0.25)
        y = plant.topside()
        rows.append((t, y.p_pump, y.q_pump, plant.p_bit, plant.q_bit))
        plant.step()
    return np.array(rows)


def test_estimator_tracks_a_known_trajectory():
    traj = _open_loop_trajectory()
    est = BottomholeEstimator(EstimatorParams(), 0.01)
    out = np.array([est.step(p, q)[:2] for _, p, q, _, _ in traj])
    assert np.ptp(traj[:, 3]) > 15.0  # the trajectory is far from steady
    assert np.max(np.abs(out[:, 0] - traj[:, 3])) < 0.4  # bar
    assert np.max(np.abs(out[:, 1] - traj[:, 4])) * 60000 < 4.0  # l/min


def test_estimator_converges_from_a_wrong_start():
    traj = _open_loop_trajectory()
    est = BottomholeEstimator(EstimatorParams(), 0.01)
    est.reset(traj[0, 1], traj[0, 2])
    est.q_bit_hat, est.zeta_hat = 0.02, 300.0  # far off: 1200 l/min and 36 bar
    out = np.array([est.step(p, q)[:2] for _, p, q, _, _ in traj])
    late = traj[:, 0] > 3.0
    assert np.max(np.abs(out[late, 0] - traj[late, 3])) < 0.4
    assert np.max(np.abs(out[late, 1] - traj[late, 4])) * 60000 < 4.0


def test_projection_keeps_estimates_in_bounds_under_garbage_inputs():
    p = EstimatorParams(q_bit_min=0.0, q_bit_max=0.03, zeta_min=100.0, zeta_max=600.0)
    est = BottomholeEstimator(p, 0.01)
    rng = np.random.default_rng(3)
    for _ in range(5000):
        e = est.step(float(rng.uniform(-500, 1500)), float(rng.uniform(0, 0.1)))
        assert 0.0 <= e.q_bit_hat <= 0.03
        assert 100.0 <= e.zeta_hat <= 600.0
        assert math.isfinite(e.p_bit)


def test_start_on_steady_rig_has_no_transient():
    plant = Plant(PlantParams(), Inputs())
    est = BottomholeEstimator(EstimatorParams(), 0.01)
    for _ in range(500):
        y = plant.topside()
        e = est.step(y.p_pump, y.q_pump)
        assert e.p_bit == pytest.approx(320.0, abs=1e-9)
        plant.step()


def test_runtime_refuses_unstable_live_gain_and_keeps_state():
    rt = EstimatorRuntime()
    rt.process(0.0, 91.5, 0.01)
    before = rt.estimator.params
    with pytest.raises(ValueError, match="unstable"):
        rt.set_parameter("gamma_1", 900.0)
    assert rt.estimator.params == before and rt.params["gamma_1"] == before.gamma_1
    change = rt.set_parameter("c1", 5.0, source="test")
    assert change.old == 20.0 and change.new == 5.0 and rt.estimator.params.c1 == 5.0


def test_telemetry_correction_removes_drill_string_bias():
    """F_d +20 %, rho_d +2 % in the plant: the raw estimate is biased, the corrected one not."""
    plant = Plant(PlantParams(F_d=165000 * 1.2, rho_d=1250e-5 * 1.02), Inputs())
    rt = EstimatorRuntime({"telemetry_blend_time": 5.0})
    from mpd_plant_sim.telemetry import MudPulseTelemetry
    tel = MudPulseTelemetry(10.0, 3.0)
    for k in range(12000):
        t = k * 0.01
        y = plant.topside()
        words = [(w.sample_time, w.p_bit) for w in tel.update(t, plant.p_bit, plant.q_bit,
                                                                y.q_pump)]
        e = rt.process(t, y.p_pump, y.q_pump, words).estimate
        plant.step()
    # F_d +20 % adds 3.3 bar of friction, rho_d +2 % removes 4.9 bar of head: -1.6 bar
    assert e.raw.p_bit - plant.p_bit == pytest.approx(-1.6, abs=0.05)
    assert e.p_bit == pytest.approx(plant.p_bit, abs=0.05)
    assert e.correction == pytest.approx(plant.p_bit - e.raw.p_bit, abs=0.05)
