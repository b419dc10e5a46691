"""The monitor streams its CSV: the same rows as the whole run assembled from the bag."""

import numpy as np
from mpd_rig.bagio import read_run
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import COLUMNS
from mpd_rig.timeseries import read_csv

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
