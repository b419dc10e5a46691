"""mpd-benchmark: the seven tests, their KPIs and the side-by-side report (offline and ROS)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mpd_rig.analysis import benchmark as bench
from mpd_rig.analysis.margins import CRITERIA, MarginCriteria, Margins
from mpd_rig.cli import benchmark as cli
from mpd_rig.cli.benchmark import contender
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import get_scenario

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "pi_controller.py"


def test_every_test_has_its_scenario_and_the_codes_are_checked():
    assert [t.code for t in bench.TESTS] == [f"T{i}" for i in range(1, 8)]
    for test in bench.TESTS:
        get_scenario(test.scenario)
    assert get_scenario("bench_t6_margins_nominal").excitation is not None
    with pytest.raises(ValueError, match="T9"):
        bench.tests(["T1", "T9"])


def test_step_kpis_of_a_known_response():
    # a first-order response (time constant 5 s) to each set-point step of T1: rise to 90 %
    # after 5 ln 10 s, inside ±5 % after 5 ln 20 s, no overshoot
    scenario = get_scenario("setpoint_steps")
    t = np.arange(0.0, 700.0 + 1e-9, 0.01)
    r = bench.setpoint(scenario, t, 340.0)
    p = np.empty_like(t)
    p[0] = r[0]
    a = math.exp(-0.01 / 5.0)
    for k in range(1, len(t)):
        p[k] = a * p[k - 1] + (1 - a) * r[k - 1]
    out = bench.score(bench.BY_CODE["T1"], {"t": t, "p_bit": p, "z_c": np.zeros_like(t)},
                      scenario)
    assert len(out["steps"]) == 6
    assert out["rise_90_mean"] == pytest.approx(5 * math.log(10), abs=0.02)
    assert out["settle_max"] == pytest.approx(5 * math.log(20), abs=0.02)
    assert out["overshoot_max"] == pytest.approx(0.0, abs=1e-9)
    assert out["iaw"] == 0.0


def test_the_trapped_error_of_t5_is_read_at_100_plus_4_t_r():
    scenario = get_scenario("pump_shutdown")
    t = np.arange(0.0, 350.0 + 1e-9, 0.01)
    p = 320.0 + np.where(t >= 220.0, 2.0, 0.0) - np.where(t >= 300.0, 5.0, 0.0)
    out = bench.score(bench.BY_CODE["T5"], {"t": t, "p_bit": p, "z_c": np.zeros_like(t)},
                      scenario)
    assert out["trapped_error"] == 2.0 and out["recovery_error"] == -3.0
    assert out["max_error"] == -3.0


def test_the_estimator_error_is_scored_and_reported():
    # p̄_bit off the true p_bit by a 0.3 bar bump at 100 s and −0.7 bar at 200 s: the worst 0.7
    scenario = get_scenario("pump_shutdown")
    t = np.arange(0.0, 350.0 + 1e-9, 0.01)
    p = np.full_like(t, 340.0)
    est = p + np.where(np.abs(t - 100.0) < 1.0, 0.3, 0.0) - np.where(t > 200.0, 0.7, 0.0)
    out = bench.score(bench.BY_CODE["T5"], {"t": t, "p_bit": p, "p_bit_est": est,
                                            "z_c": np.zeros_like(t)}, scenario)
    assert out["estimator_error"] == pytest.approx(0.7, abs=1e-12)
    about = {"l1": {"regulates": "p_bit", "run": "offline", "command": "l1"}}
    report = bench.markdown({"l1": {"T5": out}}, about)
    assert "| estimator error, max |p̄_bit − p_bit| (bar) | 0.7 |" in report


def margins_of(gm_db, pm_deg, s_max, delay_margin):
    return Margins(gm_db, 0.2, pm_deg, 0.1, delay_margin, s_max, 0.2)


def test_the_margin_criteria_pass_at_their_bounds_and_name_what_misses():
    assert (CRITERIA.s_max, CRITERIA.gm_db, CRITERIA.pm_deg, CRITERIA.delay_margin) == (
        2.0, 6.0, 35.0, 1.0)
    assert CRITERIA.check(margins_of(6.0, 35.0, 2.0, 1.001)) == {}
    assert CRITERIA.check(margins_of(math.inf, 35.0, 2.0, 1.001)) == {}  # no phase crossover
    below = CRITERIA.check(margins_of(5.99, 34.9, 2.01, 1.0))
    assert below == {"S_max": "S_max 2.01 > 2", "GM": "GM 5.99 dB < 6 dB",
                     "PM": "PM 34.9° < 35°", "delay margin": "delay margin 1 s ≤ 1 s"}
    assert CRITERIA.check(margins_of(10.0, -20.0, 1.5, 0.0)).keys() == {"PM", "delay margin"}
    assert CRITERIA.check(margins_of(10.0, math.nan, 1.5, math.nan)) == {
        "PM": "PM not found in the band", "delay margin": "delay margin not found in the band"}
    assert MarginCriteria(pm_deg=20.0).check(margins_of(10.0, 25.0, 1.5, 2.0)) == {}
    assert str(CRITERIA) == "S_max ≤ 2, GM ≥ 6 dB, PM ≥ 35°, delay margin > 1 s"


def test_the_report_states_the_margin_criteria_and_marks_each_controller():
    # T6 as identified for the aggressive L1 design (fails every criterion) and the SIMC PI
    results = {"aggressive": {"T6": bench.margin_scores(margins_of(3.74, 25.1, 3.29, 0.475))},
               "pi": {"T6": bench.margin_scores(margins_of(11.6, 56.9, 1.57, 3.71))}}
    assert results["aggressive"]["T6"]["margin_failures"] == [
        "S_max 3.29 > 2", "GM 3.74 dB < 6 dB", "PM 25.1° < 35°", "delay margin 0.475 s ≤ 1 s"]
    assert results["pi"]["T6"]["margin_failures"] == []
    about = {n: {"regulates": "p_bit", "run": "offline", "command": n} for n in results}
    report = bench.markdown(results, about)
    assert "| T6 stability margins, nominal point | gain margin (dB), ≥ 6 | 3.74 | 11.6 |" in report
    for row in ("| phase margin (°), ≥ 35 | 25.1 | 56.9 |", "| S_max, ≤ 2 | 3.29 | 1.57 |",
                "| delay margin (s), > 1 | 0.475 | 3.71 |",
                "| margin criteria | fail: S_max, GM, PM, delay margin | pass |"):
        assert f"|  {row}" in report, row
    assert ("T6/T7 margin criteria, on the margins identified from the run: S_max ≤ 2, "
            "GM ≥ 6 dB, PM ≥ 35°, delay margin > 1 s") in report
    assert "margin criteria" not in bench.markdown({"pi": {"T2": {"rmse": 0.1}}}, about)


def test_controllers_are_named_and_described():
    assert contender("l1", {}).law == "l1"
    mine = contender("mine=python ctrl.py --gain 2", {"mine": "p_choke (top-side)"})
    assert mine.command == ("python", "ctrl.py", "--gain", "2")
    assert mine.describe(False) == {"regulates": "p_choke (top-side)", "run": "ROS lock-step",
                                    "command": "python ctrl.py --gain 2"}
    assert contender("python /x/my_ctrl.py", {}).name == "my_ctrl"


def test_several_designs_give_a_column_each(capsys):
    """--design A,B: our L1 once per design, named l1:A, l1:B; one design keeps the name l1;
    a repeated, empty or unknown design, or several without l1, is refused."""
    assert cli.designs("gentle") == ("gentle",)
    assert cli.designs("default, paper") == ("default", "paper")
    who = cli.contenders(["pi", "l1", "mine=python c.py"], {"l1": "p_bit"},
                         cli.designs("default,gentle,paper"))
    assert [(w.name, w.law, w.design) for w in who] == [
        ("pi", "pi", ""), ("l1:default", "l1", "default"), ("l1:gentle", "l1", "gentle"),
        ("l1:paper", "l1", "paper"), ("mine", "", "")]
    assert who[1].params == {"controller_type": "l1", "design": "default"}
    assert who[2].regulates == "p_bit" and who[2].describe(False)["command"] == (
        "controller_type=l1, design=gentle")
    assert [(w.name, w.design) for w in cli.contenders(["l1", "pi"], {}, ("gentle",))] == [
        ("l1", "gentle"), ("pi", "")]
    for bad in ("gentle,gentle", "gentle,", "list,paper"):
        with pytest.raises(SystemExit):
            cli.main(["--controller", "l1", "--out", "/nonexistent/x", "--design", bad])
        assert "distinct designs" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--controller", "l1", "--out", "/nonexistent/x", "--design", "default,bold"])
    assert "unknown design 'bold'" in capsys.readouterr().err
    assert cli.main(["--controller", "pi", "--out", "/nonexistent/x", "--design",
                     "default,gentle"]) == 2
    assert "several designs need --controller l1" in capsys.readouterr().err
    assert cli.main(["--design", "list"]) == 0 and "aggressive_9" in capsys.readouterr().out


def run_cli(*args):
    return subprocess.run([executable("mpd-benchmark"), *args], capture_output=True, text=True,
                          timeout=1500)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_offline_report_side_by_side(tmp_path):
    out = run_cli("--controller", "l1", "--controller", "pi", "--tests", "T2,T6",
                  "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    report = (tmp_path / "report.md").read_text()
    assert "| test | KPI | l1 | pi |" in report and "offline (mpd-sim)" in report
    written = json.loads((tmp_path / "results.json").read_text())
    assert set(written["meta"]) == {"commit", "machine", "date", "command"}
    assert written["meta"]["command"].startswith("mpd-benchmark --controller l1")
    results = written["results"]
    for name in ("l1", "pi"):
        assert results[name]["T2"]["rmse"] > 0.0
        assert 0.0 < results[name]["T2"]["estimator_error"] < 5.0
        t6 = results[name]["T6"]
        assert t6["gain_margin_db"] > 0 and 0 < t6["phase_margin_deg"] < 90
        assert t6["excitation_amplitude"] == 0.005
        measured = margins_of(t6["gain_margin_db"], t6["phase_margin_deg"], t6["s_max"],
                              t6["delay_margin"])
        assert t6["margin_verdict"] == CRITERIA.verdict(measured)
    assert results["pi"]["T6"]["margin_verdict"] == "pass"  # the SIMC PI meets the criteria
    assert "| margin criteria |" in report and str(CRITERIA) in report
    # the PI is the more robust loop, the L1 the better disturbance rejection
    assert results["pi"]["T6"]["phase_margin_deg"] > results["l1"]["T6"]["phase_margin_deg"]
    assert results["l1"]["T2"]["iae"] < results["pi"]["T2"]["iae"]
    for name in ("T2.png", "T6.png", "report.png", "l1/T2.csv", "pi/T6.csv"):
        assert (tmp_path / name).stat().st_size > 0, name


def test_bad_arguments_are_refused_with_the_reason(tmp_path):
    out = run_cli("--controller", "l1", "--tests", "T8", "--out", str(tmp_path))
    assert out.returncode == 2 and "unknown tests ['T8']" in out.stderr
    out = run_cli("--controller", "a=x", "--controller", "a=y", "--out", str(tmp_path))
    assert out.returncode == 2 and "two controllers with one name" in out.stderr


@pytest.mark.timeout(900)
def test_a_controller_of_your_own_in_lock_step(tmp_path, domain_id):
    env_cmd = f"example={sys.executable} {EXAMPLE}"
    out = subprocess.run([executable("mpd-benchmark"), "--controller", env_cmd,
                          "--controller", "pi", "--tests", "T3", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=1500,
                         env={**__import__("os").environ, "ROS_DOMAIN_ID": str(domain_id)})
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["controllers"]["example"]["run"] == "ROS lock-step"
    t3 = results["results"]["example"]["T3"]
    assert 0.0 < t3["rmse"] < 5.0 and t3["iaw"] > 0.0
    assert "| test | KPI | example | pi |" in (tmp_path / "report.md").read_text()


def test_a_file_in_the_command_is_found_from_the_callers_folder(monkeypatch):
    monkeypatch.chdir(ROOT)
    who = contender("python examples/pi_controller.py", {})
    assert who.command == ("python", str(EXAMPLE)) and who.name == "pi_controller"


@pytest.mark.timeout(600)
def test_a_controller_that_exits_fails_its_test_at_once(tmp_path, domain_id):
    out = subprocess.run([executable("mpd-benchmark"), "--controller",
                          f"broken={sys.executable} -c 'raise SystemExit(3)'", "--tests", "T3",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=600,
                         env={**__import__("os").environ, "ROS_DOMAIN_ID": str(domain_id)})
    assert out.returncode == 1
    assert "broken T3 failed: T3: the controller exited" in out.stderr
    assert "| T3 flow ramps |" not in (tmp_path / "report.md").read_text()
