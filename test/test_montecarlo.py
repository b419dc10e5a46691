"""Monte Carlo batches: each run equals the single offline run of its plant; seeds repeat,
chunk by chunk."""

import dataclasses

import numpy as np
import pytest
from mpd_rig.montecarlo import study as mc
from mpd_rig.montecarlo.workers import InProcess, Study
from mpd_rig.offline import nominal
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario

#: a short study's settings (36 s runs, the bounds from 35 s)
SHORT = mc.Settings(duration=36.0, oscillation=mc.Oscillation(window=1.0))
#: the design the slow oscillation and the former targets are measured on
AGGRESSIVE = {"controller": {"design": "aggressive_9"}}


def single_run(scenario, plants, i, controller_type, controller=()):
    plant = {name: float(plants[name][i]) for name in mc.RANGES}
    controller = {"controller_type": controller_type,
                  "tau_0": float(mc.controller_batch(plants)["tau_0"][i]), **dict(controller)}
    return simulate(scenario, {"plant": plant, "controller": controller})


def shortened(name, duration):
    """Scenario ``name`` cut to ``duration`` (s), its events kept."""
    scenario = get_scenario(name)
    assert all(e.t < duration for e in scenario.events)
    return dataclasses.replace(scenario, duration=duration)


@pytest.mark.slow
@pytest.mark.parametrize("name, controller_type, duration", [
    ("paper_integrated", "l1", 40.0), ("paper_integrated", "pi", 40.0),  # the 20 bar step
    ("paper_pump_drop", "l1", 60.0),  # a plant event (pump drop at 40 s) in the batch
    ("paper_steps", "pi", 110.0),  # set-point events (50 s, 100 s) in the batch
])
def test_batch_runs_equal_single_runs(name, controller_type, duration):
    scenario = shortened(name, duration)
    plants = mc.draw_plants(3, seed=7)
    plants["tau"][0] = 1.0  # the widest delay of the range, τ_0 = 0.9 s
    t, r, p, u = mc.run_batch(scenario, plants, controller_type)
    for i in range(3):
        single = single_run(scenario, plants, i, controller_type)
        np.testing.assert_allclose(t, single["t"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r, single["r"], rtol=0, atol=1e-12)
        assert np.max(np.abs(p[:, i] - single["p_bit"])) < 1e-9
        assert np.max(np.abs(u[:, i] - single["u_c"])) < 1e-12


@pytest.mark.slow
def test_batch_runs_with_the_scaled_input_equal_single_runs():
    # input_scaling: sqrt_dp scales each run's input by its own p_choke (an array per sample)
    scenario, design = shortened("paper_pump_drop", 60.0), {"input_scaling": "sqrt_dp"}
    plants = mc.draw_plants(3, seed=7)
    _, _, p, _ = mc.run_batch(scenario, plants, "l1", {"controller": design})
    _, _, unscaled, _ = mc.run_batch(scenario, plants, "l1", {"controller": {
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
    e = plants["tau_0_error"]  # τ_0 = τ (1 + e), e ~ U(−0.5, 0.5) by default
    assert mc.TAU_0_ERROR == (-0.5, 0.5)
    assert -0.5 <= e.min() < -0.49 and 0.49 < e.max() <= 0.5
    np.testing.assert_array_equal(mc.controller_batch(plants)["tau_0"], plants["tau"] * (1 + e))
    narrow = mc.draw_plants(2000, seed=3, tau_0_error=(-0.2, 0.1))
    assert -0.2 <= narrow["tau_0_error"].min() < -0.19 and 0.09 < narrow["tau_0_error"].max() <= 0.1
    assert all(np.array_equal(narrow[k], plants[k]) for k in mc.RANGES)  # the same plants
    fixed = mc.draw_plants(5, seed=3, tau_0_error=(-1.0, -1.0))  # τ_0 = 0: no compensation
    assert not np.any(mc.controller_batch(fixed)["tau_0"])
    for bad in ((0.5, -0.5), (-1.5, 0.0), (0.0, np.nan)):
        with pytest.raises(ValueError, match="delay error range"):
            mc.Settings(tau_0_error=bad)


def test_each_chunk_draws_from_its_own_spawned_seed():
    n, chunk, seed = 5, 2, 3
    children = np.random.SeedSequence(seed).spawn(3)
    base = nominal.plant_params()
    expected = {name: [] for name in mc.DRAWN}
    for child, size in zip(children, (2, 2, 1), strict=True):
        rng = np.random.default_rng(child)
        for name, (lo, hi, relative) in mc.RANGES.items():
            draw = rng.uniform(lo, hi, chunk)[:size]
            expected[name].append(draw * (getattr(base, name) if relative else 1.0))
        expected["tau_0_error"].append(rng.uniform(-0.5, 0.5, chunk)[:size])
    plants = mc.draw_plants(n, seed, chunk)
    for name in mc.DRAWN:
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


@pytest.mark.slow
def test_statistics_repeat_with_the_seed_and_change_without_it(tmp_path):
    scenario = get_scenario("paper_integrated")

    def study(seed, folder):
        return Study(scenario, 6, seed, tmp_path / folder, 4, SHORT).run(InProcess())

    a, b, c = study(11, "a"), study(11, "b"), study(12, "c")
    assert a["summary"] == b["summary"] and a["per_run"] == b["per_run"]
    assert a["summary"] != c["summary"]
    table = mc.format_table(a)
    assert "l1" in table and "pi" in table and "seed 11" in table
    assert 0.0 <= a["l1_win_rate_iae"] <= 1.0
    assert a["l1_win_rate_iae_event"] is None  # paper_integrated has no event


def test_metrics_on_a_known_response():
    t = np.arange(0.0, 50.01, 0.01)
    r = np.full_like(t, 340.0)
    p = np.column_stack([340.0 - 20.0 * np.exp(-t / 5.0), np.full_like(t, 342.0)])
    u = np.full_like(p, 0.3)
    m = mc.metrics(t, r, p, u, mc.BOUNDS["paper_integrated"], mc.Oscillation(window=10.0))
    # ∫20 e^{-t/5} dt over held samples (mpd_rig.analysis.kpi): the geometric left sum, 0.1 %
    # above the integral 100 (1 − e^{-10}) at dt = 10 ms
    q = np.exp(-0.01 / 5.0)
    assert m["iae"][0] == pytest.approx(20.0 * 0.01 * (1 - q ** 5000) / (1 - q), rel=1e-9)
    assert m["iae"][0] == pytest.approx(100.0 * (1 - np.exp(-10.0)), rel=2e-3)
    assert m["settle"][0] == pytest.approx(5.0 * np.log(20.0), abs=0.02)
    assert m["overshoot"][1] == pytest.approx(2.0) and m["settle"][1] == t[-1]
    assert m["ok"].tolist() == [True, False]
    assert m["p_bit_pp"][1] == 0.0 and m["u_c_pp"].tolist() == [0.0, 0.0]
    assert m["iae_event"].tolist() == [0.0, 0.0]  # paper_integrated has no event
    with pytest.raises(ValueError, match="shorter than the oscillation window"):
        mc.metrics(t, r, p, u, mc.BOUNDS["paper_integrated"])  # 50 s against 100 s


def test_the_event_share_of_the_iae_starts_at_the_event():
    # a constant 2 bar error before the pump drop's 40 s and 1 bar after: IAE 2·40 + 1·60 over
    # held samples, of which the event's share is the 60 bar·s from 40 s on
    t = np.arange(0.0, 100.001, 0.01)
    r = np.full_like(t, 340.0)
    p = np.column_stack([np.where(t < 40.0, 338.0, 339.0), np.full_like(t, 340.0)])
    u = np.full_like(p, 0.3)
    m = mc.metrics(t, r, p, u, mc.BOUNDS["paper_pump_drop"], mc.Oscillation(window=10.0))
    assert m["iae"][0] == pytest.approx(140.0, abs=0.02)
    assert m["iae_event"][0] == pytest.approx(60.0, abs=0.02)
    assert m["iae_event"][1] == 0.0
    assert mc.win_rate(np.array([1.0, 2.0, 3.0, 4.0]), np.array([2.0, 2.0, 1.0, 5.0])) == 0.625


@pytest.mark.slow
def test_settings_change_every_run_and_are_part_of_the_study(tmp_path, scenario_file):
    # mpd-montecarlo --set: an L1 design for the whole study, as the scenario's initial values
    import json
    import subprocess

    from mpd_rig.cli.montecarlo import with_settings
    from mpd_rig.processes.launcher import executable

    design = {"controller": {"gamma_omega": 1.157, "predictor_input": "command",
                             "predictor_gain": 0.0}}
    scenario = get_scenario("paper_integrated")
    changed = with_settings(scenario, design)
    assert changed.initial["controller"]["gamma_omega"] == 1.157
    assert changed.initial["controller"]["r"] == scenario.initial["controller"]["r"]
    for bad in ({"controller": {"gamma_omgea": 1.0}}, {"controller": {"gamma_omega": -1.0}}):
        with pytest.raises((KeyError, ValueError)):
            with_settings(scenario, bad)

    def run(out, *sets, extra=()):
        argv = [executable("mpd-montecarlo"), str(scenario_file), "-n", "6", "--no-plot",
                "--duration", "36", "--oscillation-window", "1", "--out", str(out), *extra]
        return subprocess.run(argv + [x for s in sets for x in ("--set", s)], capture_output=True,
                              text=True, timeout=300)

    sets = [f"controller.{k}={v}" for k, v in design["controller"].items()]
    done = run(tmp_path / "a", *sets, extra=("--summary", str(tmp_path / "s" / "a.json")))
    assert done.returncode == 0, done.stderr
    assert "settings: controller.gamma_omega=1.157" in done.stdout
    plain = run(tmp_path / "b")
    assert plain.returncode == 0, plain.stderr
    a, b = (json.loads((tmp_path / x / "results.json").read_text()) for x in ("a", "b"))
    assert a["settings"] == design and b["settings"] == {}
    # the summary: the study without its per-plant arrays, with where it comes from
    kept = json.loads((tmp_path / "s" / "a.json").read_text())
    assert "per_run" not in kept and "plants" not in kept and "per_run" in a
    assert kept["summary"] == a["summary"] and kept["worst"] == a["worst"]
    assert kept["provenance"] == a["provenance"]
    assert {"commit", "machine", "date"} <= set(kept["provenance"])
    assert "--summary" in kept["provenance"]["command"]
    assert kept["provenance"]["command"].startswith("mpd-montecarlo ")
    assert a["per_run"]["l1"]["iae"] != b["per_run"]["l1"]["iae"]  # the design changed the runs
    assert a["per_run"]["pi"]["iae"] == b["per_run"]["pi"]["iae"]  # and not the PI's
    # a stored study resumes only with the same settings
    again = run(tmp_path / "a")
    assert again.returncode == 2 and "scenario_sha256" in again.stderr, again.stderr
    bad = run(tmp_path / "c", "pump.q_pump=0.01")
    assert bad.returncode == 2 and "unknown node 'pump'" in bad.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("name", "passing", "winning"), [("paper_integrated", 0.99, 0.5),
                                                          ("paper_pump_drop", 0.95, 0.9)])
def test_aggressive_9_meets_the_former_monte_carlo_targets(name, passing, winning):
    # the targets at N = 1000, seed 1, with τ_0 = 0.9 τ and the bounds alone over the
    # scenario's 100 s (measured: pass 99.4 % and 100 %, IAE win 93.4 % and 100 %;
    # gentle 100 % / 100 %, 54.1 % / 100 %; the paper's structure: 97.2 % / 93.0 %,
    # 1.9 % / 98.6 %); the study's τ_0 = τ (1 + e) and 300 s runs are
    # test_a_slowly_growing_oscillation_fails_the_study_and_the_linear_loop_sees_it
    scenario, bounds = get_scenario(name), mc.bounds_for(name)
    plants = mc.draw_plants(1000, 1, tau_0_error=(-0.1, -0.1))
    l1, pi = (mc.metrics(*mc.run_batch(scenario, plants, c, AGGRESSIVE if c == "l1" else None),
                         bounds, None) for c in ("l1", "pi"))
    assert np.mean(l1["ok"]) >= passing
    assert np.mean(l1["iae"] < pi["iae"]) >= winning


def test_the_oscillation_bound_fails_a_run_that_meets_the_bounds():
    # p_bit within ±1 bar of r from 35 s (the bounds hold over the whole run and its first
    # 100 s), with a sustained 0.3 bar oscillation over the last 100 s, or a command
    # oscillating by 0.02 of the opening: both fail the pass, which only the bounds would let by
    t = np.arange(0.0, 300.0, 0.01)
    r = np.full_like(t, 340.0)
    settled = 340.0 - 20.0 * np.exp(-t / 5.0)
    wave = np.sin(2 * np.pi * 0.43 * t) * (t >= 150.0)
    p = np.column_stack([settled, settled + 0.15 * wave, settled + 0.04 * wave, settled])
    u = np.full_like(p, 0.3)
    u[:, 3] += 0.01 * wave
    bounds = mc.BOUNDS["paper_integrated"]
    m = mc.metrics(t, r, p, u, bounds)
    assert m["bounds_ok"].all() and m["short_ok"].all()
    assert m["p_bit_pp"][1] == pytest.approx(0.3, rel=1e-3) and m["u_c_pp"][3] == pytest.approx(
        0.02, rel=1e-3)
    assert m["ok"].tolist() == [True, False, True, False]
    assert mc.metrics(t, r, p, u, bounds, None)["ok"].all()  # the bounds alone pass them all


@pytest.fixture(scope="module")
def slow_oscillation():
    """Plants 0 and 30 of seed 1 with the default delay error: with aggressive_9 plant 30
    (τ 0.971 s, τ_0 0.623 s) has an L1 loop pole outside the unit circle and oscillates
    slowly; plant 0 (τ 0.910 s, τ_0 1.066 s) is stable. Their 300 s paper_integrated runs,
    one per plant and controller, stacked as a study's chunk."""
    scenario = dataclasses.replace(get_scenario("paper_integrated"), duration=mc.DURATION)
    drawn = mc.draw_plants(31, seed=1)
    plants = {k: v[[0, 30]] for k, v in drawn.items()}
    runs, traces = {}, {}
    for c in mc.CONTROLLERS:
        ov = AGGRESSIVE if c == "l1" else None
        singles = [single_run(scenario, plants, i, c, (ov or {}).get("controller", {}))
                   for i in range(2)]
        t, r = singles[0]["t"], singles[0]["r"]
        p, u = (np.column_stack([s[k] for s in singles]) for k in ("p_bit", "u_c"))
        runs[c] = (mc.metrics(t, r, p, u, mc.bounds_for("paper_integrated"))
                   | mc.linear_metrics(scenario, plants, c, ov))
        traces[c] = t, p
    return plants, runs, traces


@pytest.mark.slow
def test_a_slowly_growing_oscillation_fails_the_study_and_the_linear_loop_sees_it(
        slow_oscillation):
    _, runs, _ = slow_oscillation
    l1 = runs["l1"]
    # the linearised loop: plant 30 unstable (|z| 1.00085), plant 0 stable (0.99307)
    assert l1["radius"][0] < 0.995 and 1.0005 < l1["radius"][1] < 1.002
    # the long run agrees: plant 0 settles; plant 30 passes its first 100 s (the study's
    # verdict when runs lasted 100 s) and then grows into a limit cycle
    assert l1["ok"].tolist() == [True, False] and l1["short_ok"].tolist() == [True, True]
    assert l1["p_bit_pp"][0] < 0.01 and l1["p_bit_pp"][1] > 1.0 and l1["u_c_pp"][1] > 0.1
    assert runs["pi"]["ok"].all() and (runs["pi"]["radius"] < 1.0).all()


@pytest.mark.slow
def test_the_oscillation_grows_at_the_unstable_pole_s_frequency(slow_oscillation):
    # p_bit's peak-to-peak over 200-300 s is more than twice that over 100-200 s (measured
    # 0.51 → 1.93 bar), at the frequency of the pole S_max sits on (0.1396 Hz; the clipped
    # limit cycle 5 % faster, 0.147 Hz; within 3 % of that)
    _, runs, traces = slow_oscillation
    t, p = traces["l1"]
    x = p[:, 1]
    assert np.ptp(x[t >= 200.0]) > 2.0 * np.ptp(x[(t >= 100.0) & (t < 200.0)])
    late = t >= 200.0
    y = x[late] - np.mean(x[late])
    ups = t[late][1:][(y[:-1] < 0.0) & (y[1:] >= 0.0)]
    f_sim = 1.0 / np.mean(np.diff(ups))
    assert f_sim / runs["l1"]["f_s_max"][1] == pytest.approx(1.05, abs=0.03)


@pytest.mark.slow
def test_results_list_the_worst_plants_and_the_pass_definition(slow_oscillation):
    plants, runs, _ = slow_oscillation
    result = mc.study_result("paper_integrated", 1, mc.bounds_for("paper_integrated"),
                             [mc.ChunkResult(plants, runs)])
    worst = result["worst"]["l1"]
    assert [w["index"] for w in worst] == [1, 0]  # the unstable plant first
    assert not worst[0]["linearly_stable"] and worst[0]["tau"] == plants["tau"][1]
    assert worst[0]["tau_0"] == pytest.approx(plants["tau"][1] * (1 + plants["tau_0_error"][1]))
    assert worst[0]["plant"] == "seed 1 plant 1" and not worst[0]["ok"]
    s = result["summary"]["l1"]
    assert s["linearly_unstable"] == 1 and s["pass_rate"] == 0.5
    assert s["failed"]["passing_the_bounds_over_the_first_100_s"] == 1
    assert s["s_max"]["p100"] == pytest.approx(runs["l1"]["s_max"][0])  # the stable plant's
    assert result["study_settings"]["tau_0_error"] | {} == {
        "low": -0.5, "high": 0.5, "distribution": "uniform", "tau_0": "tau * (1 + e)"}
    assert "p_bit peak-to-peak < 0.1 bar" in result["pass_definition"]
    table = mc.format_table(result)
    assert "pass: robustness claim" in table and "command's < 0.01" in table
    assert "linearly unstable 1 (0 of them pass)" in table


def test_the_worst_plants_are_the_linearly_unstable_first_then_by_s_max():
    plants = mc.draw_plants(4, seed=2)
    base = {k: np.zeros(4) for k in mc.METRICS} | {"ok": np.ones(4, bool),
                                                  "bounds_ok": np.ones(4, bool),
                                                  "short_ok": np.ones(4, bool)}
    l1 = base | {"radius": np.array([0.99, 1.001, 0.98, 1.01]),
                 "s_max": np.array([50.0, 10.0, 2.0, 3.0])}
    result = mc.study_result("paper_integrated", 2, mc.bounds_for("paper_integrated"),
                             [mc.ChunkResult(plants, {"l1": l1, "pi": base | {
                                 "radius": np.full(4, 0.9), "s_max": np.ones(4)}})])
    assert [w["index"] for w in result["worst"]["l1"]] == [3, 1, 0, 2]
    assert result["summary"]["l1"]["linearly_unstable"] == 2
    assert result["summary"]["l1"]["linearly_unstable_passing"] == 2
    assert result["summary"]["l1"]["s_max"]["p100"] == 50.0  # of the stable plants
