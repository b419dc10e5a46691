"""The run's observer streams its CSV: the same rows as the whole run assembled from the bag,
and the same as the monitor's of a run without recording and the offline run's."""

import numpy as np
from mpd_rig.observers.assembly import read_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import COLUMNS, read_csv

#: a recorded run's one observer is the recorder
WAIT = ("estimator", "controller", "recorder")


def test_the_streamed_csv_of_a_topside_outage_is_the_whole_run_of_the_bag(rig):
    # lock-step through a 5 s top-side outage: truth without top side and estimate, and the
    # controller's holds repeating the step it last answered
    scenario = "topside_dropout"
    r = rig(scenario=scenario, wait_for=WAIT,
            params={"plant": {"duration": float(get_scenario(scenario).duration)}})
    r.start_rig(bag="bag")
    assert "monitor" not in r.procs
    assert r.wait("plant", 240.0) == 0, r.log("plant")[-3000:]
    assert r.wait("recorder", 60.0) == 0, r.log("recorder")[-3000:]
    streamed = read_csv(r.workdir / "timeseries.csv")
    whole, _ = read_run(r.workdir / "bag")
    assert list(streamed) == list(COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(streamed[c], whole[c], err_msg=c)
    n = len(streamed["t"])
    assert n == 10001
    assert f"wrote {n} samples" in r.log("recorder")
    assert "0 late values" in r.log("recorder"), r.log("recorder")[-2000:]
    lost = (streamed["t"] > 60.5) & (streamed["t"] < 64.5)
    assert np.isnan(streamed["p_pump"][lost]).all() and not np.isnan(streamed["p_bit"]).any()


def test_a_recorded_runs_csv_is_the_monitor_only_runs_and_the_offline_runs(rig):
    # the same lock-step run twice: recorded (the recorder writes CSV and bag, ends by itself
    # with the run, without a signal) and without recording (the monitor writes the CSV)
    scenario = "paper_integrated"
    params = {"plant": {"duration": float(get_scenario(scenario).duration)}}
    recorded = rig(sub="recorded", scenario=scenario, wait_for=WAIT, params=params)
    recorded.start_rig(bag="bag")
    assert sorted(recorded.procs) == ["controller", "estimator", "plant", "recorder"]
    assert recorded.wait("plant", 240.0) == 0, recorded.log("plant")[-3000:]
    assert recorded.wait("recorder", 60.0) == 0, recorded.log("recorder")[-3000:]
    log = recorded.log("recorder")
    assert "mpd-record: " in log and "0 late values" in log, log[-2000:]
    assert (recorded.workdir / "bag" / "metadata.yaml").exists()
    recorded.stop_all()  # one rig at a time in the test's domain
    bare = rig(sub="monitor_only", scenario=scenario,
               wait_for=("estimator", "controller", "monitor"), params=params)
    bare.start_rig()
    assert "recorder" not in bare.procs
    assert bare.wait("plant", 240.0) == 0, bare.log("plant")[-3000:]
    assert bare.wait("monitor", 60.0) == 0, bare.log("monitor")[-3000:]
    streamed = read_csv(recorded.workdir / "timeseries.csv")
    monitored = read_csv(bare.workdir / "timeseries.csv")
    whole, _ = read_run(recorded.workdir / "bag")
    offline = simulate(get_scenario(scenario)).data
    assert len(streamed["t"]) == len(offline["t"]) == 10001
    for c in COLUMNS:
        np.testing.assert_array_equal(streamed[c], monitored[c], err_msg=c)
        np.testing.assert_array_equal(whole[c], streamed[c], err_msg=c)
    for c in ("p_bit", "p_bit_est", "u_c", "z_c", "p_choke"):
        np.testing.assert_array_equal(streamed[c], offline[c], err_msg=c)
