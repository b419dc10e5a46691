"""Monte Carlo batches: each run equals the single offline run of its plant; seeds repeat,
chunk by chunk."""

import numpy as np
import pytest
from mpd_rig import montecarlo as mc
from mpd_rig import nominal
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import simulate
from mpd_rig.study_workers import InProcess, Study


def single_run(scenario, plants, i, controller_type, controller=()):
    plant = {name: float(values[i]) for name, values in plants.items()}
    controller = {"controller_type": controller_type,
                  "tau_0": float(mc.controller_batch(plants)["tau_0"][i]), **dict(controller)}
    return simulate(scenario, {"plant": plant, "controller": controller})


@pytest.mark.parametrize("name, controller_type", [
    ("paper_integrated", "l1"), ("paper_integrated", "pi"),
    ("paper_pump_drop", "l1"),  # a plant event (pump drop) in the batch
    ("paper_steps", "pi"),  # set-point events in the batch
])
def test_batch_runs_equal_single_runs(name, controller_type):
    scenario = get_scenario(name)
    plants = mc.draw_plants(3, seed=7)
    plants["tau"][0] = 1.0  # the widest delay of the range, τ_0 = 0.9 s
    t, r, p = mc.run_batch(scenario, plants, controller_type)
    for i in range(3):
        single = single_run(scenario, plants, i, controller_type)
        np.testing.assert_allclose(t, single["t"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r, single["r"], rtol=0, atol=1e-12)
        assert np.max(np.abs(p[:, i] - single["p_bit"])) < 1e-9


def test_batch_runs_with_the_scaled_input_equal_single_runs():
    # input_scaling: sqrt_dp scales each run's input by its own p_choke (an array per sample)
    scenario, design = get_scenario("paper_pump_drop"), {"input_scaling": "sqrt_dp"}
    plants = mc.draw_plants(3, seed=7)
    _, _, p = mc.run_batch(scenario, plants, "l1", {"controller": design})
    _, _, unscaled = mc.run_batch(scenario, plants, "l1", {"controller": {
        "input_scaling": "opening"}})
    assert np.max(np.abs(p - unscaled)) > 0.05
    for i in range(3):
        single = single_run(scenario, plants, i, "l1", design)
        assert np.max(np.abs(p[:, i] - single["p_bit"])) < 1e-9


def test_draws_cover_the_stated_ranges():
    plants = mc.draw_plants(2000, seed=3)
    for name, (lo, hi, relative) in mc.RANGES.items():
        scale = plants[name] / (getattr(nominal.plant_params(), name) if relative else 1.0)
        assert lo <= scale.min() < lo + 0.01 and hi - 0.01 < scale.max() <= hi, name


def test_each_chunk_draws_from_its_own_spawned_seed():
    n, chunk, seed = 5, 2, 3
    children = np.random.SeedSequence(seed).spawn(3)
    base = nominal.plant_params()
    expected = {name: [] for name in mc.RANGES}
    for child, size in zip(children, (2, 2, 1), strict=True):
        rng = np.random.default_rng(child)
        for name, (lo, hi, relative) in mc.RANGES.items():
            draw = rng.uniform(lo, hi, chunk)[:size]
            expected[name].append(draw * (getattr(base, name) if relative else 1.0))
    plants = mc.draw_plants(n, seed, chunk)
    for name in mc.RANGES:
        np.testing.assert_array_equal(plants[name], np.concatenate(expected[name]), name)
    # plant j of a seed is the same whatever N; no two plants are alike
    fewer = mc.draw_plants(3, seed, chunk)
    assert all(np.array_equal(fewer[k], plants[k][:3]) for k in mc.RANGES)
    assert len(set(plants["tau"])) == n


def test_bad_study_sizes_and_seeds_are_refused():
    with pytest.raises(ValueError, match="at least one run"):
        mc.chunk_sizes(0)
    with pytest.raises(ValueError, match="non-negative"):
        mc.chunk_seeds(-1, 1)
    assert mc.chunk_sizes(2500) == [1000, 1000, 500]


def test_statistics_repeat_with_the_seed_and_change_without_it(tmp_path):
    scenario = get_scenario("paper_integrated")
    scenario = type(scenario)(**{**scenario.__dict__, "duration": 40.0})

    def study(seed, folder):
        return Study(scenario, 6, seed, tmp_path / folder, chunk=4).run(InProcess())

    a, b, c = study(11, "a"), study(11, "b"), study(12, "c")
    assert a["summary"] == b["summary"] and a["per_run"] == b["per_run"]
    assert a["summary"] != c["summary"]
    table = mc.format_table(a)
    assert "l1" in table and "pi" in table and "seed 11" in table
    assert 0.0 <= a["l1_win_rate_iae"] <= 1.0


def test_metrics_on_a_known_response():
    t = np.arange(0.0, 50.01, 0.01)
    r = np.full_like(t, 340.0)
    p = np.column_stack([340.0 - 20.0 * np.exp(-t / 5.0), np.full_like(t, 342.0)])
    m = mc.metrics(t, r, p, mc.BOUNDS["paper_integrated"])
    # ∫20 e^{-t/5} dt over held samples (mpd_rig.kpi): the geometric left sum, 0.1 % above the
    # integral 100 (1 − e^{-10}) at dt = 10 ms
    q = np.exp(-0.01 / 5.0)
    assert m["iae"][0] == pytest.approx(20.0 * 0.01 * (1 - q ** 5000) / (1 - q), rel=1e-9)
    assert m["iae"][0] == pytest.approx(100.0 * (1 - np.exp(-10.0)), rel=2e-3)
    assert m["settle"][0] == pytest.approx(5.0 * np.log(20.0), abs=0.02)
    assert m["overshoot"][1] == pytest.approx(2.0) and m["settle"][1] == t[-1]
    assert m["ok"].tolist() == [True, False]


def test_settings_change_every_run_and_are_part_of_the_study(tmp_path, scenario_file):
    # mpd-montecarlo --set: an L1 design for the whole study, as the scenario's initial values
    import json
    import subprocess

    from mpd_rig.cli.montecarlo import with_settings
    from mpd_rig.launcher import executable

    design = {"controller": {"gamma_omega": 1.157, "predictor_input": "command",
                             "predictor_gain": 0.0}}
    scenario = get_scenario("paper_integrated")
    changed = with_settings(scenario, design)
    assert changed.initial["controller"]["gamma_omega"] == 1.157
    assert changed.initial["controller"]["r"] == scenario.initial["controller"]["r"]
    for bad in ({"controller": {"gamma_omgea": 1.0}}, {"controller": {"gamma_omega": -1.0}}):
        with pytest.raises((KeyError, ValueError)):
            with_settings(scenario, bad)

    def run(out, *sets):
        argv = [executable("mpd-montecarlo"), str(scenario_file), "-n", "6", "--no-plot",
                "--out", str(out)] + [x for s in sets for x in ("--set", s)]
        return subprocess.run(argv, capture_output=True, text=True, timeout=300)

    sets = [f"controller.{k}={v}" for k, v in design["controller"].items()]
    done = run(tmp_path / "a", *sets)
    assert done.returncode == 0, done.stderr
    assert "settings: controller.gamma_omega=1.157" in done.stdout
    plain = run(tmp_path / "b")
    assert plain.returncode == 0, plain.stderr
    a, b = (json.loads((tmp_path / x / "results.json").read_text()) for x in ("a", "b"))
    assert a["settings"] == design and b["settings"] == {}
    assert a["per_run"]["l1"]["iae"] != b["per_run"]["l1"]["iae"]  # the design changed the runs
    assert a["per_run"]["pi"]["iae"] == b["per_run"]["pi"]["iae"]  # and not the PI's
    # a stored study resumes only with the same settings
    again = run(tmp_path / "a")
    assert again.returncode == 2 and "scenario_sha256" in again.stderr, again.stderr
    bad = run(tmp_path / "c", "pump.q_pump=0.01")
    assert bad.returncode == 2 and "unknown node 'pump'" in bad.stderr


@pytest.mark.parametrize(("name", "passing", "winning"), [("paper_integrated", 0.99, 0.5),
                                                          ("paper_pump_drop", 0.95, 0.9)])
def test_the_default_design_meets_the_monte_carlo_targets(name, passing, winning):
    # issue 10, item 2, at README's N = 1000, seed 1 (measured: pass 99.4 % and 100 %, IAE win
    # 93.4 % and 100 %; GENTLE_DESIGN 100 % / 100 %, 54.1 % / 100 %; the paper's structure:
    # 97.2 % / 93.0 %, 1.9 % / 98.6 %)
    bounds = mc.bounds_for(name)
    chunk = mc.run_chunk(get_scenario(name), bounds, mc.chunk_seeds(1, 1)[0], 1000)
    result = mc.study_result(name, 1, bounds, [chunk])
    assert result["summary"]["l1"]["pass_rate"] >= passing
    assert result["l1_win_rate_iae"] >= winning
