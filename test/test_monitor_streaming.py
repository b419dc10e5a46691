"""The monitor streams its CSV: the same rows as the whole run assembled from the bag."""

import numpy as np
from mpd_rig.observers.assembly import read_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import COLUMNS, read_csv

WAIT = ("estimator", "controller", "monitor", "recorder")


def test_the_streamed_csv_of_a_topside_outage_is_the_whole_run_of_the_bag(rig):
    # lock-step through a 5 s top-side outage: truth without top side and estimate, and the
    # controller's holds repeating the step it last answered
    scenario = "topside_dropout"
    r = rig(scenario=scenario, wait_for=WAIT,
            params={"plant": {"duration": float(get_scenario(scenario).duration)}})
    r.start_rig(bag="bag")
    assert r.wait("plant", 240.0) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    r.stop("recorder")
    streamed = read_csv(r.workdir / "timeseries.csv")
    whole, _ = read_run(r.workdir / "bag")
    assert list(streamed) == list(COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(streamed[c], whole[c], err_msg=c)
    n = len(streamed["t"])
    assert n == 10001
    assert f"wrote {n} samples" in r.log("monitor")
    assert "0 late values" in r.log("monitor"), r.log("monitor")[-2000:]
    lost = (streamed["t"] > 60.5) & (streamed["t"] < 64.5)
    assert np.isnan(streamed["p_pump"][lost]).all() and not np.isnan(streamed["p_bit"]).any()


def test_observers_together_write_the_same_csv_and_a_complete_bag_from_one_process(rig):
    # the recorder as a second node of the monitor's process (run_rig.sh
    # --observers-together): the lock-step run is the offline one, the bag holds every
    # sample and is closed when the monitor ends, without a signal
    scenario = "paper_integrated"
    r = rig(scenario=scenario, wait_for=WAIT,
            params={"plant": {"duration": float(get_scenario(scenario).duration)}})
    r.start_rig(bag="bag", observers_together=True)
    assert "recorder" not in r.procs
    assert r.wait("plant", 240.0) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    log = r.log("monitor")
    assert "mpd-record: " in log and "0 late values" in log, log[-2000:]
    streamed = read_csv(r.workdir / "timeseries.csv")
    whole, _ = read_run(r.workdir / "bag")
    offline = simulate(get_scenario(scenario)).data
    assert len(streamed["t"]) == len(offline["t"]) == 10001
    for c in ("p_bit", "p_bit_est", "u_c", "z_c", "p_choke"):
        np.testing.assert_array_equal(streamed[c], offline[c], err_msg=c)
        np.testing.assert_array_equal(whole[c], streamed[c], err_msg=c)
    assert (r.workdir / "bag" / "metadata.yaml").exists()
