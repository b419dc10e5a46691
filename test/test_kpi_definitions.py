"""One definition of every KPI in the project: mpd-kpi, the paper claims, Monte Carlo and
mpd-benchmark give the same number for the same run."""

import numpy as np
import pytest
from mpd_rig.analysis import benchmark as bench
from mpd_rig.analysis.kpi import compute_kpis, iae, settling_time
from mpd_rig.analysis.paper_claims import settle_time
from mpd_rig.montecarlo import study as mc
from mpd_rig.scenarios import get_scenario


@pytest.fixture(scope="module")
def run(offline):
    return offline.run("paper_integrated")


def test_the_settling_time_is_interpolated_and_batched():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    e = np.array([3.0, 2.0, 0.0, 0.5])  # leaves |e| <= 1 at 1.5 s for good
    assert settling_time(t, e, 1.0) == 1.5
    assert settling_time(t, np.zeros(4), 1.0) == 0.0
    assert np.isnan(settling_time(t, np.array([0.0, 0.0, 0.0, 2.0]), 1.0))
    both = settling_time(t, np.stack([e, -e], axis=1), 1.0)
    assert both.tolist() == [1.5, 1.5]


def test_iae_holds_samples_and_is_batched():
    t = np.array([0.0, 1.0, 3.0])
    e = np.array([1.0, -2.0, 100.0])  # the last sample has no width
    assert iae(t, e) == 5.0
    assert iae(t, np.stack([e, 2 * e], axis=1)).tolist() == [5.0, 10.0]


def test_the_paper_claims_and_mpd_kpi_agree(run):
    t, p = run["t"], run["p_bit"]
    kpi = compute_kpis(run, band_min=1.0, band_fraction=0.0)
    (step,) = kpi.steps
    assert settle_time(t, p, 340.0, 1.0) == step.settling_time
    assert iae(t, p - run["r"]) == pytest.approx(kpi.total.iae, rel=1e-12)


def test_monte_carlo_and_mpd_kpi_agree(run):
    t, r, p = run["t"], run["r"], run["p_bit"]
    metrics = mc.metrics(t, r, p[:, None], run["u_c"][:, None],
                         mc.bounds_for("paper_integrated"))
    kpi = compute_kpis({"t": t, "r": np.full(len(t), r[0]), "p_bit": p})
    assert metrics["iae"][0] == pytest.approx(kpi.total.iae, rel=1e-12)
    assert metrics["settle"][0] == settle_time(t, p, r[0], mc.BAND)


def test_mpd_benchmark_reports_what_mpd_kpi_computes(run):
    scenario = get_scenario("paper_integrated")
    out = bench.score(bench.BY_CODE["T2"], run, scenario)
    kpi = compute_kpis(run)
    assert out["iae"] == kpi.total.iae and out["rmse"] == kpi.total.rmse
    assert out["iaw"] == kpi.total.z_c_travel
