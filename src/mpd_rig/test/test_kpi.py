"""Benchmark-style KPIs (mpd_rig.analysis.kpi) against hand-computed values; the mpd-kpi,
mpd-plot CLIs."""

import json
import math
import re
import subprocess

import numpy as np
import pytest
from mpd_rig.analysis.kpi import SKIP_GROUPS, compute_kpis, infer_command_period, segment_starts
from mpd_rig.cli import kpi as kpi_cli
from mpd_rig.cli import plot as plot_cli
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import write_csv

DT = 0.01  # s, the plant's sample time


def grid(duration: float) -> np.ndarray:
    return np.arange(int(round(duration / DT)) + 1) * DT


def first_order(r0=320.0, delta=10.0, tau=2.0, t_step=10.0, duration=50.0):
    """p = r0 + Δ(1 − e^{−(t − t_step)/τ}) after a set-point step r0 → r0 + Δ at t_step."""
    t = grid(duration)
    after = t >= t_step - 1e-9
    r = np.where(after, r0 + delta, r0)
    p = np.where(after, r0 + delta * (1.0 - np.exp(-(t - t_step) / tau)), r0)
    return {"t": t, "r": r, "p_bit": p}


# ------------------------------------------------------------------ hand-computed step KPIs

def test_first_order_step_response_matches_the_closed_forms():
    delta, tau = 10.0, 2.0
    k = compute_kpis(first_order(delta=delta, tau=tau))
    assert k.boundaries == [0.0, 10.0] and [s.cause for s in k.segments] == ["start", "r"]
    wait, s = k.segments
    assert not wait.has_step and math.isnan(wait.rise_time) and wait.iae == 0.0
    assert s.has_step and s.step == delta and s.r_before == 320.0 and s.band == 0.5
    assert s.rise_time == pytest.approx(tau * math.log(9.0), abs=1e-4)  # 10-90 %: 4.394 s
    assert s.time_to_90 == pytest.approx(tau * math.log(10.0), abs=1e-4)  # benchmark: 4.605 s
    assert s.settling_time == pytest.approx(tau * math.log(20.0), abs=DT)  # ±5 %: 5.991 s
    assert s.settled and s.overshoot == 0.0 and s.max_error == -delta
    # continuous integrals IAE = Δτ = 20, ISE = Δ²τ/2 = 100, ITAE = Δτ² = 40, within the
    # rectangle rule's relative error of about Δt/τ (0.5 %)
    assert s.iae == pytest.approx(delta * tau, rel=1e-2)
    assert s.ise == pytest.approx(delta ** 2 * tau / 2.0, rel=1e-2)
    assert s.itae == pytest.approx(delta * tau ** 2, rel=1e-2)
    # and exactly the zero-order-hold sums Σ e_k Δt of the sampled trace (q = e^{−Δt/τ})
    q = math.exp(-DT / tau)
    assert s.iae == pytest.approx(delta * DT / (1.0 - q), rel=1e-6)
    assert s.ise == pytest.approx(delta ** 2 * DT / (1.0 - q * q), rel=1e-6)
    assert s.itae == pytest.approx(delta * DT ** 2 * q / (1.0 - q) ** 2, rel=1e-6)
    assert s.rmse == pytest.approx(math.sqrt(s.ise / 40.0), rel=1e-12)
    assert abs(s.steady_state_error) < 1e-6  # mean over the last 4 s (10 %)
    assert k.total.iae == pytest.approx(wait.iae + s.iae, rel=1e-12)
    assert k.total.itae > s.itae  # the run's ITAE counts time from the run's start
    assert math.isnan(k.total.rise_time) and math.isnan(k.total.step)


def test_band_floor_and_window_parameters():
    data = first_order(delta=10.0, tau=2.0)
    s = compute_kpis(data, band_fraction=0.05, band_min=1.0).segments[1]
    assert s.band == 1.0 and s.settling_time == pytest.approx(2.0 * math.log(10.0), abs=DT)
    s = compute_kpis(data, band_fraction=0.02).segments[1]
    assert s.band == 0.2 and s.settling_time == pytest.approx(2.0 * math.log(50.0), abs=DT)
    s = compute_kpis(data, ss_window=40.0).segments[1]  # the whole step segment: −IAE / 40 s
    assert s.steady_state_error == pytest.approx(-s.iae / 40.0, rel=1e-3)


def test_known_overshoot_of_a_downward_second_order_step():
    # ζ = 0.5, ω_n = 1 rad/s: overshoot e^{−πζ/√(1−ζ²)} = 16.30 % of |Δ| at t = π/ω_d
    zeta, delta, t_step = 0.5, -20.0, 5.0
    t = grid(80.0)
    wd = math.sqrt(1.0 - zeta ** 2)
    tau = np.clip(t - t_step, 0.0, None)
    y = 1.0 - np.exp(-zeta * tau) * (np.cos(wd * tau) + zeta / wd * np.sin(wd * tau))
    data = {"t": t, "r": np.where(t >= t_step - 1e-9, 340.0 + delta, 340.0),
            "p_bit": 340.0 + delta * y}
    s = compute_kpis(data).segments[1]
    expected = abs(delta) * math.exp(-math.pi * zeta / wd)  # 3.2606 bar
    assert s.overshoot == pytest.approx(expected, rel=1e-4)
    assert s.overshoot > 0.0 and s.step == delta and s.settled
    # p first reaches 90 % of the step (338 - 18 = 322 bar) before the peak at π/ω_d = 3.63 s
    assert 0.0 < s.time_to_90 < math.pi / wd


def test_no_overshoot_and_unsettled_step_are_explicit():
    data = first_order(delta=10.0, tau=20.0, duration=30.0)  # ends at 1 − e^{−1} = 63 %
    s = compute_kpis(data).segments[1]
    assert not s.settled and math.isnan(s.settling_time)
    assert math.isnan(s.rise_time) and math.isnan(s.time_to_90)  # 90 % never reached
    assert s.overshoot == 0.0


def test_initial_set_point_offset_counts_as_a_step():
    # the paper's runs: p_bit starts at 320 bar with r = 340 from t = 0
    data = first_order(r0=320.0, delta=20.0, tau=3.0, t_step=0.0, duration=40.0)
    data["r"][:] = 340.0
    (s,) = compute_kpis(data).segments
    assert s.cause == "start" and s.step == 20.0 and s.r_before == 320.0
    assert s.rise_time == pytest.approx(3.0 * math.log(9.0), abs=1e-4)
    (s,) = compute_kpis(data, initial_step_min=25.0).segments
    assert not s.has_step and math.isnan(s.rise_time)


# ------------------------------------------------------------------ actuator KPIs

def choke_ramp(period: float = DT):
    """u_c: 0.1 until 10 s, up to 0.6 at 60 s, held, down to 0.2 at 100 s, held to 120 s,
    sampled every `period` and held in between: travel 0.5 + 0.4 = 0.9; the velocity goes
    0 → 0.01 → 0 → −0.02 → 0 1/s, so ∫|ü| dt = 0.01 + 0.01 + 0.02 + 0.02 = 0.06 1/s."""
    t = grid(120.0)
    held = np.floor(t / period + 1e-9) * period
    u = np.interp(held, [0.0, 10.0, 60.0, 80.0, 100.0, 120.0], [0.1, 0.1, 0.6, 0.6, 0.2, 0.2])
    return {"t": t, "r": np.full_like(t, 320.0), "p_bit": np.full_like(t, 320.0), "u_c": u,
            "z_c": u.copy()}


@pytest.mark.parametrize("period", [DT, 0.05])
def test_choke_travel_and_effort_of_a_ramp(period):
    data = choke_ramp(period)
    assert infer_command_period(data["t"], data["u_c"]) == pytest.approx(period, rel=1e-6)
    k = compute_kpis(data)
    assert k.command_period == pytest.approx(period, rel=1e-6)
    assert k.total.u_c_travel == pytest.approx(0.9, abs=1e-9)
    assert k.total.u_c_effort == pytest.approx(0.06, abs=1e-6)
    assert k.total.z_c_travel == pytest.approx(0.9, abs=1e-9)
    if period == DT:
        assert k.total.z_c_effort == pytest.approx(0.06, abs=1e-6)
    # split at 70 s: the rise is in the first segment, the fall in the second
    k = compute_kpis(data, [70.0])
    first, second = k.segments
    assert [first.cause, second.cause] == ["start", "event"]
    assert first.u_c_travel == pytest.approx(0.5, abs=1e-9)
    assert second.u_c_travel == pytest.approx(0.4, abs=1e-9)
    assert first.u_c_effort == pytest.approx(0.02, abs=1e-6)
    assert second.u_c_effort == pytest.approx(0.04, abs=1e-6)


def test_time_saturated_and_at_limits_are_nan_safe():
    t = grid(100.0)
    sat = np.where((t >= 20.0 - 1e-9) & (t < 35.0 - 1e-9), 1.0, 0.0)
    sat[:100] = np.nan  # the first second: no command yet
    u = np.where(sat == 1.0, 1.0, 0.4)
    u[:100] = np.nan
    data = {"t": t, "r": np.full_like(t, 320.0), "p_bit": np.full_like(t, 320.0),
            "u_c": u, "saturated": sat}
    s = compute_kpis(data).total
    assert s.time_saturated == pytest.approx(15.0, abs=1e-9)
    assert s.fraction_at_limits == pytest.approx(15.0 / 99.0, abs=1e-9)  # of the valid 99 s
    assert s.skipped["saturated"] == 100 and s.skipped["u_c"] == 100
    assert s.u_c_travel == pytest.approx(1.2, abs=1e-12)  # 0.4 → 1 → 0.4


# ------------------------------------------------------------------ gaps and bad input

def test_nan_samples_are_skipped_and_counted():
    data = first_order(delta=10.0, tau=2.0)
    n = len(data["t"])
    clean = compute_kpis(data).segments[1]
    data["p_bit"] = data["p_bit"].copy()
    data["p_bit"][2000:2010] = np.nan  # 10 samples in the step segment (t = 20 ... 20.09 s)
    data["r"] = data["r"].copy()
    data["r"][:50] = np.nan  # the monitor's columns before the first command
    data["p_bit_est"] = data["p_bit"] + 0.25
    data["p_bit_est"][:300] = np.nan
    data["u_c"] = np.full(n, np.nan)  # no command at all
    k = compute_kpis(data)
    wait, s = k.segments
    assert k.boundaries == [0.0, 10.0] and wait.skipped["error"] == 50
    assert s.skipped == {"error": 10, "p_bit_est": 10, "q_bit_est": s.n_samples, "u_c":
                         s.n_samples, "z_c": s.n_samples, "saturated": s.n_samples}
    assert k.total.skipped["p_bit_est"] == 310 and set(k.total.skipped) == set(SKIP_GROUPS)
    assert s.max_p_est_error == pytest.approx(0.25)
    assert s.rise_time == pytest.approx(clean.rise_time, abs=1e-12)
    # the gap's 10 samples (e = −10 e^{−5} ≈ −0.067 bar) are not in the integral
    gap = sum(10.0 * math.exp(-(10.0 + j * DT) / 2.0) * DT for j in range(10))
    assert s.iae == pytest.approx(clean.iae - gap, rel=1e-9)
    for name in ("u_c_travel", "u_c_effort", "fraction_at_limits", "max_q_est_error",
                 "z_c_travel", "time_saturated"):
        assert math.isnan(getattr(s, name)), name  # nothing to compute from: NaN, not 0
    assert k.missing_columns == ["q_bit", "q_bit_est", "z_c", "saturated"]
    doc = json.loads(json.dumps(k.to_dict(), allow_nan=False))
    assert doc["segments"][1]["u_c_travel"] is None
    assert doc["segments"][1]["rise_time"] == pytest.approx(clean.rise_time)


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("p_bit"), "missing required column(s) p_bit"),
    (lambda d: (d.pop("t"), d.pop("r")), "missing required column(s) t, r"),
    (lambda d: d.__setitem__("t", d["t"][::-1].copy()), "t must increase strictly"),
    (lambda d: d["t"].__setitem__(7, d["t"][6]), "t must increase strictly: t[6]"),
    (lambda d: d["t"].__setitem__(3, np.nan), "t has 1 non-finite"),
    (lambda d: d.__setitem__("u_c", np.zeros(5)), "columns differ in length"),
    (lambda d: [d.__setitem__(c, d[c][:1]) for c in ("t", "r", "p_bit")], "at least 2"),
])
def test_unusable_input_raises_a_clear_value_error(change, message):
    data = first_order(duration=20.0)
    change(data)
    with pytest.raises(ValueError, match=re.escape(message)):
        compute_kpis(data)


def test_segments_split_at_events_and_merge_close_boundaries():
    t = grid(100.0)
    r = np.where(t >= 30.05 - 1e-9, 330.0, 320.0)  # the change one control instant after 30 s
    starts = segment_starts(t, r, [30.0, 60.0, -5.0, 100.0, 250.0])
    assert [(round(t[k], 6), c) for k, c in starts] == [(0.0, "start"), (30.0, "r+event"),
                                                        (60.0, "event")]
    # a rate-limited set-point ramp (a change every control instant) is one step
    ramp = np.interp(np.floor(t / 0.05 + 1e-9) * 0.05, [0.0, 40.0, 50.0], [320.0, 320.0, 330.0])
    starts = segment_starts(t, ramp)
    assert [round(t[k], 6) for k, _ in starts] == [0.0, 40.05]
    s = compute_kpis({"t": t, "r": ramp, "p_bit": ramp}).segments[1]
    assert s.cause == "r" and s.r_before == 320.0 and s.r_target == 330.0 and s.step == 10.0
    assert s.iae == 0.0


# ------------------------------------------------------------------ the offline rig

@pytest.mark.slow
def test_setpoint_steps_scenario_segments_and_settling(offline):
    scenario = get_scenario("setpoint_steps")
    data = offline.run("setpoint_steps")
    k = compute_kpis(data, [e.t for e in scenario.events])
    assert k.boundaries == [0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]
    assert [s.cause for s in k.segments] == ["start"] + ["r+event"] * 6
    assert [s.t_end for s in k.segments] == pytest.approx([100.0 * i for i in range(1, 8)])
    wait, *steps = k.segments
    # the wait: nothing moves but rounding (4e-9 of travel in 100 s: the scaled input's
    # z_c = v/s round-trips through the measured p_choke, which then varies by 1e-10 bar)
    assert not wait.has_step and wait.u_c_travel < 1e-7
    assert [s.step for s in steps] == [10.0, -10.0, 20.0, -20.0, 30.0, -30.0]
    assert k.steps == steps
    for s in steps:
        assert s.settled and 0.0 < s.settling_time < 60.0, s
        assert 0.0 < s.rise_time < s.time_to_90 < s.settling_time, s
        assert 0.0 <= s.overshoot < 0.2 * abs(s.step) and abs(s.steady_state_error) < 0.1
        assert s.u_c_travel > 0.0 and s.skipped == dict.fromkeys(SKIP_GROUPS, 0)
    assert k.total.iae == pytest.approx(sum(s.iae for s in k.segments), rel=1e-9)
    assert k.total.u_c_travel == pytest.approx(sum(s.u_c_travel for s in k.segments))
    assert k.command_period == pytest.approx(0.05)
    assert k.total.time_saturated > 0.0 and k.missing_columns == []


# ------------------------------------------------------------------ the CLIs

@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    """A run folder written by mpd-sim: setpoint_steps for 150 s (the wait and one step)."""
    out = tmp_path_factory.mktemp("kpi") / "run"
    done = subprocess.run([executable("mpd-sim"), "setpoint_steps", "--duration", "150",
                           "--no-plot", "--out", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    return out


def test_mpd_kpi_prints_the_table_and_writes_json(sim_run, tmp_path):
    out = tmp_path / "k.json"
    done = subprocess.run([executable("mpd-kpi"), str(sim_run / "timeseries.csv"), "--json",
                           str(out), "--band-fraction", "0.02", "--band-min", "0.3"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert "2 segments" in lines[0] and lines[1].split()[:3] == ["seg", "cause", "t_start"]
    assert lines[3].split()[:2] == ["0", "start"] and lines[4].split()[:2] == ["1", "r"]
    assert lines[5].split()[0] == "total" and f"wrote {out}" in done.stdout
    doc = json.loads(out.read_text())
    assert {"input", "kind", "segments", "total", "band_fraction", "band_min", "boundaries",
            "command_period", "event_times", "missing_columns", "u_limits"} <= set(doc)
    assert doc["band_fraction"] == 0.02 and doc["band_min"] == 0.3 and doc["kind"] == "csv"
    assert doc["boundaries"] == [0.0, 100.0]
    step = doc["segments"][1]
    assert step["step"] == 10.0 and step["band"] == 0.3 and 0.0 < step["settling_time"] < 60.0
    assert {"rise_time", "time_to_90", "overshoot", "steady_state_error", "iae", "ise", "itae",
            "rmse", "max_error", "max_p_est_error", "max_q_est_error", "u_c_travel",
            "z_c_travel", "u_c_effort", "z_c_effort", "time_saturated",
            "fraction_at_limits", "skipped"} <= set(step)
    assert doc["segments"][0]["rise_time"] is None  # NaN as JSON null


def test_mpd_plot_renders_a_png_next_to_the_run(sim_run):
    done = subprocess.run([executable("mpd-plot"), str(sim_run), "--scenario",
                           "setpoint_steps"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "1 events marked" in done.stdout  # 100 s; the later events are after the run
    png = (sim_run / "figures.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000


def test_kpi_cli_on_a_run_folder_defaults_to_kpi_json(sim_run, capsys):
    assert kpi_cli.main([str(sim_run), "--event", "120"]) == 0
    doc = json.loads((sim_run / "kpi.json").read_text())
    assert doc["boundaries"] == [0.0, 100.0, 120.0] and doc["event_times"] == [120.0]
    assert "3 segments" in capsys.readouterr().out


@pytest.mark.parametrize("cli", [kpi_cli, plot_cli])
def test_clis_reject_bad_input_with_exit_2(cli, tmp_path, capsys):
    name = "mpd-kpi" if cli is kpi_cli else "mpd-plot"
    assert cli.main([str(tmp_path / "nope.csv")]) == 2
    assert f"{name}: error: " in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert cli.main([str(tmp_path / "empty")]) == 2
    assert "neither a CSV file, a run folder" in capsys.readouterr().err
    (tmp_path / "junk.csv").write_text("t,r\n1,2,3\n")
    assert cli.main([str(tmp_path / "junk.csv")]) == 2
    assert "not a run time-series CSV" in capsys.readouterr().err
    t = grid(1.0)
    write_csv(tmp_path / "short.csv", {"t": t, "r": t})
    assert cli.main([str(tmp_path / "short.csv")]) == 2
    assert "p_bit" in capsys.readouterr().err
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    assert cli.main([str(bag)]) == 2
    assert "bag" in capsys.readouterr().err
