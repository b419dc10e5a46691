"""End-to-end: the three real node processes on a time-scaled clock, against the offline core."""

import numpy as np
import pytest
from mpd_l1_controller.params import PAPER_DESIGN
from mpd_rig.analysis.margins import identify_run, margins
from mpd_rig.analysis.paper_claims import CHECKS, check
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import read_csv

# wall-clock allowance for one run on a loaded 2-core machine (lock-step runs at ~10-20x)
RUN_TIMEOUT = 240.0


# paper_delay_compensated runs 600 s; its claim (within ±1 bar from 40 s on) means the same
# over its first 400 s, so the ROS run stops there, the first 400 s of the offline run to the bit
LOCKSTEP_DURATION = {"paper_delay_compensated": 400.0}


def ros_run(rig, scenario, mode="lockstep", scale=1.0, params=None, duration=None):
    params = {k: dict(v) for k, v in (params or {}).items()}
    plant = params.setdefault("plant", {})
    plant.update(time_mode=mode, time_scale=float(scale),
                 duration=float(duration or get_scenario(scenario).duration))
    r = rig(scenario=scenario, params=params)
    r.start_rig()
    code = r.wait("plant", RUN_TIMEOUT)
    assert code == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    for node in ("estimator", "controller"):
        assert r.alive(node), f"{node} died:\n{r.log(node)[-3000:]}"
    return read_csv(r.workdir / "timeseries.csv"), r


def compare(ros, offline):
    assert len(ros["t"]) == len(offline["t"])
    np.testing.assert_allclose(ros["t"], offline["t"], atol=1e-9)
    return float(np.max(np.abs(ros["p_bit"] - offline["p_bit"])))


def assert_identical(ros, offline):
    """Every column of the ROS run's time series (measurements, estimates, the command, the
    controller's adaptive states, mode) equals the offline run's to the last bit (offline
    runs may have more: the excitation u_exc is not in the monitor's CSV)."""
    assert len(ros) >= 20 and set(ros) <= set(offline), sorted(set(ros) - set(offline))
    different = [k for k in ros if not np.array_equal(np.asarray(ros[k], float),
                                                      np.asarray(offline[k], float),
                                                      equal_nan=True)]
    assert not different, f"columns not bit-identical to offline: {different}"


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_lockstep_run_reproduces_paper_and_matches_offline(rig, offline, name):
    ros, _ = ros_run(rig, name, duration=LOCKSTEP_DURATION.get(name))
    whole = offline.run(name)
    n = len(ros["t"])
    assert ros["t"][-1] == pytest.approx(LOCKSTEP_DURATION.get(name, whole["t"][-1]), abs=0.011)
    assert_identical(ros, {k: v[:n] for k, v in whole.items()})  # float64 survives CDR, CSV
    for column in ("p_bit_est", "u_c", "q_bit"):
        assert not np.isnan(ros[column]).any(), f"{column} has gaps: samples were lost"
    claims = check(name, ros)
    assert all(c.holds for c in claims), "\n".join(map(str, claims))


@pytest.mark.wallclock
def test_free_running_at_10x_tracks_offline(rig, offline):
    # x10 (one frame per control period) leaves room on a loaded 2-core machine; the highest
    # passing scale is a benchmark figure (bench_free_scale.py)
    ros, r = ros_run(rig, "paper_integrated", mode="free", scale=10.0)
    assert compare(ros, offline.run("paper_integrated")) < 0.5
    assert "cannot keep time_scale" not in r.log("plant")


def test_lockstep_controller_period_not_a_multiple_of_dt_matches_offline(rig, offline):
    # a 45 ms controller on the 10 ms plant: its instants t_0 + n·T fall between samples, so
    # frames hold 4 or 5 samples, each ending at the first sample at or after an instant; the
    # plant waits there for the command, so the run is the offline run exactly
    controller = {"control_period": 0.045}
    ros, _ = ros_run(rig, "paper_integrated", params={"controller": controller})
    assert_identical(ros, offline.run("paper_integrated", **controller))
    assert compare(ros, offline.run("paper_integrated")) > 1e-3  # the period does change the run


def test_telemetry_correction_removes_bias_end_to_end(rig, offline):
    # without the correction the biased model leaves p_bit > 1 bar off (offline; a lock-step
    # ROS run is the offline run, as the corrected one below shows again)
    raw = offline.run("telemetry_bias_uncorrected")
    last = raw["t"] >= 180.0
    assert np.mean(raw["p_bit"][last] - 340.0) > 1.0
    corrected, _ = ros_run(rig, "telemetry_bias")
    last = corrected["t"] >= 180.0
    assert np.max(np.abs(corrected["p_bit"][last] - 340.0)) < 0.3
    assert_identical(corrected, offline.run("telemetry_bias"))


def test_lockstep_with_the_paper_structure_matches_offline(rig, offline):
    # the paper's structure (u_c in the predictor, D(s) = 1/s; docs/model.md, 'The default
    # design') set through the node's parameters runs as offline, as the default design does
    design = dict(PAPER_DESIGN)
    ros, _ = ros_run(rig, "paper_pump_drop", params={"controller": design})
    assert_identical(ros, offline.run("paper_pump_drop", **design))
    assert compare(ros, offline.run("paper_pump_drop")) > 0.01  # the design does change the run


def test_lockstep_with_the_opening_as_input_matches_offline(rig, offline):
    # the default's input_scaling: sqrt_dp scales the L1's input by each control instant's
    # measured p_choke, which the pump drop moves (94 -> 69 bar; the paper scenarios above run
    # it); with input_scaling: opening (GENTLE_DESIGN's) p_choke is not used
    design = {"input_scaling": "opening"}
    ros, _ = ros_run(rig, "paper_pump_drop", params={"controller": design})
    assert_identical(ros, offline.run("paper_pump_drop", **design))
    assert compare(ros, offline.run("paper_pump_drop")) > 0.1


def test_lockstep_pi_baseline_matches_offline(rig, offline):
    ros, _ = ros_run(rig, "pi_integrated")
    assert_identical(ros, offline.run("pi_integrated"))
    assert np.all(ros["mode"][~np.isnan(ros["mode"])] == 3.0)  # ChokeCommand.MODE_PI
    assert np.isnan(ros["omega_hat"]).all()  # the L1 fields of ControllerState carry NaN
    assert np.max(np.abs(ros["p_bit"][ros["t"] >= 60.0] - 340.0)) < 0.1


def test_lockstep_on_the_distributed_plant_matches_offline(rig, offline):
    """The ROS plant node with model distributed steps the same core as the offline run."""
    plant = {"model": "distributed", "segments": 20}
    ros, _ = ros_run(rig, "paper_integrated", params={"plant": plant})
    distributed = simulate(get_scenario("paper_integrated"), {"plant": plant}).data
    assert_identical(ros, distributed)
    lumped = offline.run("paper_integrated")
    assert np.max(np.abs(distributed["p_bit"] - lumped["p_bit"])) > 1.0  # another plant


def test_lockstep_run_with_an_excitation_matches_offline(rig, tmp_path):
    # the plant node applies the scenario's excitation (benchmark T6/T7) before the input
    # delay, as the offline rig does; the margins come from the recorded u_c and d(t)
    scenario = tmp_path / "excited.yaml"
    scenario.write_text("name: excited\nduration: 60.0\ninitial:\n  plant: {tau: 0.5}\n"
                        "  controller: {controller_type: pi, r: 320.0}\n"
                        "excitation: {kind: multisine, amplitude: 0.005, f_min: 0.05, "
                        "f_max: 1.0, start: 5.0}\n", encoding="utf-8")
    ros, _ = ros_run(rig, str(scenario))
    offline = simulate(get_scenario(str(scenario)))
    assert_identical(ros, offline.data)
    excitation = offline.scenario.excitation
    assert margins(identify_run(ros, excitation)) == margins(identify_run(offline, excitation))


def test_two_namespaced_rigs_in_one_domain_run_without_crosstalk(rig, offline):
    # /rig1 and /rig2 share the DDS domain; each has its own topics and its own /clock, and
    # the parameter files' /**/node sections apply under either namespace
    duration = float(get_scenario("paper_integrated").duration)
    rigs = {}
    designs = {"rig1": {}, "rig2": {"a_r": -0.3}}  # two different loops: crosstalk would show
    for ns, controller in designs.items():
        params = {"plant": {"time_mode": "lockstep", "duration": duration},
                  "controller": controller}
        rigs[ns] = rig(sub=ns, scenario="paper_integrated", params=params, namespace=ns)
    for r in rigs.values():
        r.start_rig()
    for r in rigs.values():
        assert r.wait("plant", RUN_TIMEOUT) == 0, r.log("plant")[-3000:]
        assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    runs = {ns: read_csv(rigs[ns].workdir / "timeseries.csv") for ns in designs}
    assert compare(runs["rig1"], runs["rig2"]) > 0.01  # the two designs do differ
    for ns, controller in designs.items():
        # nothing of the other rig
        assert_identical(runs[ns], offline.run("paper_integrated", **controller))
