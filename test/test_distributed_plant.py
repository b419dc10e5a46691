"""The distributed plant in the offline rig: with one segment the closed loop is the Kaasa
plant's, the Monte Carlo batch runs it plant by plant as single runs do, ``mpd-sim`` writes
its profiles and ``mpd-benchmark --plant`` takes the models."""

import dataclasses

import numpy as np
import pytest
from mpd_rig.cli import sim
from mpd_rig.montecarlo.study import RANGES, controller_batch, draw_plants, run_batch
from mpd_rig.offline.simulation import Rig, simulate
from mpd_rig.scenarios import get_scenario


def _short(name: str, duration: float):
    return dataclasses.replace(get_scenario(name), duration=duration)


def test_one_segment_closed_loop_is_the_kaasa_plant():
    """paper_integrated with the distributed plant of one segment: every column the Kaasa
    plant's, p_bit within 1e-9 bar."""
    scenario = _short("paper_integrated", 40.0)
    lumped = simulate(scenario).data
    one = simulate(scenario, {"plant": {"model": "distributed", "segments": 1}}).data
    assert np.ptp(lumped["p_bit"]) > 10.0
    for name in ("p_bit", "p_bit_est", "p_choke", "p_pump"):
        np.testing.assert_allclose(one[name], lumped[name], rtol=0, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(one["u_c"], lumped["u_c"], rtol=0, atol=1e-10)


@pytest.mark.slow
def test_monte_carlo_batch_runs_each_plant_as_alone():
    """run_batch on the distributed plant (N = 10): each run is the single offline run."""
    scenario = _short("paper_integrated", 15.0)
    plants = draw_plants(3, seed=5)
    settings = {"plant": {"model": "distributed", "segments": 10}}
    t, _, p, _ = run_batch(scenario, plants, "l1", settings)
    for j in range(3):
        one = {k: float(plants[k][j]) for k in RANGES}
        tau_0 = float(controller_batch(plants)["tau_0"][j])
        rig = Rig(scenario, {"plant": {**settings["plant"], **one},
                             "controller": {"controller_type": "l1", "tau_0": tau_0}})
        np.testing.assert_allclose(p[:, j], rig.run()["p_bit"], rtol=0, atol=1e-9)
    assert np.ptp(p) > 5.0


@pytest.mark.slow
def test_mpd_sim_writes_the_profiles(tmp_path, capsys):
    """--set plant.model=distributed: profiles.npz (p_bit at the bit end) and profiles.png."""
    code = sim.main(["paper_integrated", "--duration", "5", "--out", str(tmp_path),
                     "--set", "plant.model=distributed", "--set", "plant.segments=8"])
    assert code == 0
    assert (tmp_path / "profiles.png").stat().st_size > 10_000
    prof = np.load(tmp_path / "profiles.npz")
    assert prof["p_d"].shape == (51, 9) and prof["q_a"].shape == (51, 8)
    data = np.genfromtxt(tmp_path / "timeseries.csv", delimiter=",", names=True)
    np.testing.assert_allclose(prof["p_d"][:, -1], data["p_bit"][::10], atol=1e-6)
    np.testing.assert_allclose(prof["p_a"][:, 0], prof["p_d"][:, -1])  # one bit
    np.testing.assert_allclose(prof["p_d"][:, 0], data["p_pump"][::10], atol=1e-6)
    assert prof["x_p_d"][0] == 0.0 and prof["x_p_a"][-1] == 0.0  # pump and choke on top
    assert 3500.0 < prof["x_p_d"][-1] < 3700.0  # L_d = sqrt(M_d V_d / ρ_d) = 3592 m
    assert "profiles.npz" in capsys.readouterr().out


def test_benchmark_plant_option_names_the_models(capsys):
    """mpd-benchmark --plant: each model's plant parameters; an unknown model is refused."""
    from mpd_rig.cli import benchmark

    assert benchmark.plant_models("kaasa,distributed", 12) == {
        "kaasa": {"model": "kaasa"}, "distributed": {"model": "distributed", "segments": 12}}
    for bad in ("lumped", "kaasa,kaasa", ""):
        assert benchmark.main(["--controller", "l1", "--out", "/nonexistent/x", "--plant",
                               bad]) == 2
        assert "--plant takes distinct models" in capsys.readouterr().err
    assert benchmark.main(["--controller", "l1", "--out", "/nonexistent/x", "--plant",
                           "distributed", "--segments", "0"]) == 2
    assert "segments must be an integer" in capsys.readouterr().err
