"""Stability margins (benchmark T6/T7, mpd_rig.analysis.margins): identified from offline runs
with the excitation at the plant input, against the linearised loop of the same parameters (PI)."""

import dataclasses
import functools
import math

import numpy as np
import pytest
from mpd_common.discretize import zoh
from mpd_common.excitation import Excitation
from mpd_common.scenario import ScenarioError, parse_scenario
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.pi import PIParams
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant
from mpd_plant_sim.runtime import PlantRuntime
from mpd_rig.analysis.linear_loop import loop_poles, loop_transfer
from mpd_rig.analysis.margins import (
    LoopResponse,
    analytic_response,
    identify_run,
    margins,
    response,
)
from mpd_rig.offline.simulation import Rig, simulate
from mpd_rig.scenarios import NODE_SPECS, get_scenario
from scipy.optimize import brentq

T6, T7 = "bench_t6_margins_nominal", "bench_t7_margins_connection"
#: the PI loops checked: scenario and overrides (the 1 s delay puts the delay line in the loop)
CASES = {"T6": (T6, ()), "T6 tau 1 s": (T6, (("plant", "tau", 1.0),)),
         "T6 truth": (T6, (("controller", "feedback", "truth"),)), "T7": (T7, ())}


def overrides(changes) -> dict:
    out: dict = {}
    for node, name, value in changes:
        out.setdefault(node, {})[name] = value
    return out


@functools.cache
def run(case: str):
    """(scenario, overrides, offline run) of a case."""
    name, changes = CASES[case]
    scenario, ov = get_scenario(name), overrides(changes)
    return scenario, ov, simulate(scenario, ov)


@functools.cache
def pi_case(case: str):
    """(identified, analytic at the same frequencies, analytic dense) responses of a case."""
    scenario, ov, result = run(case)
    ex = scenario.excitation
    identified = identify_run(result, ex)
    dense = np.geomspace(ex.f_min, ex.f_max, 2000)
    return (identified, analytic_response(scenario, identified.f, ov),
            analytic_response(scenario, dense, ov))


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_identified_pi_margins_are_within_10_percent_of_the_analytic_loop(case):
    # the criterion: GM (dB), PM (deg) and the delay margin within 10 % of the
    # linearised loop's (ZOH, input delay and estimator in it); measured: within 1.2 %
    identified, on_lines, dense = pi_case(case)
    m, a, a_lines = margins(identified), margins(dense), margins(on_lines)
    assert m.gm_db == pytest.approx(a.gm_db, rel=0.10), (m, a)
    assert m.pm_deg == pytest.approx(a.pm_deg, rel=0.10), (m, a)
    assert m.delay_margin == pytest.approx(a.delay_margin, rel=0.10), (m, a)
    assert m.s_max == pytest.approx(a_lines.s_max, rel=0.10), (m, a_lines)
    if case == "T7":
        # the U-tube resonance of the pumps-off well (0.047 Hz, zeta ~ 0.01) lies between the
        # 0.01 Hz lines: the identified S_max misses its peak
        assert a.s_max > 1.1 * m.s_max
    else:
        assert m.s_max == pytest.approx(a.s_max, rel=0.10), (m, a)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_identified_loop_transfer_matches_the_analytic_one_at_every_line(case):
    # tighter than the margins: a dropped ZOH (9 deg at 1 Hz) or a sample's shift of the
    # excitation (3.6 deg at 1 Hz) fails here. T6 measured 0.07 %, 0.03 deg; T7 2.7 %,
    # 1.4 deg next to its resonance (the transient of that slow mode leaks into the lines)
    identified, on_lines, _ = pi_case(case)
    gain_tol, phase_tol = (0.04, 2.0) if case == "T7" else (0.005, 0.1)
    ratio = identified.L / on_lines.L
    assert np.max(np.abs(np.abs(ratio) - 1.0)) < gain_tol
    assert np.degrees(np.max(np.abs(np.angle(ratio)))) < phase_tol
    assert np.min(identified.coherence) > 0.99


@pytest.mark.slow
def test_the_excitation_is_injected_and_the_loop_is_negative_feedback():
    scenario, _, result = run("T6")
    t, d, p = result["t"], result["u_exc"], result["p_bit"]
    before = t < scenario.excitation.start
    assert not np.any(d[before]) and np.ptp(p[before]) == 0.0  # at rest until the start
    assert np.max(np.abs(d)) == pytest.approx(scenario.excitation.amplitude, rel=1e-3)
    assert np.ptp(p[~before]) > 0.05  # bar: the plant answers the excitation
    L = identify_run(result, scenario.excitation).L
    # integral action through a negative-feedback loop: |L| >> 1 at 0.01 Hz, -180 < ∠L < -90
    assert abs(L[0]) > 3.0
    assert -180.0 < np.degrees(np.angle(L[0])) < -90.0
    _, s_measured, _ = response(t, d, d, result["u_c"] + d, scenario.excitation)
    np.testing.assert_allclose(1.0 / (1.0 + L), s_measured, rtol=1e-9)  # S = U/D


@pytest.mark.slow
def test_the_excitation_enters_the_actuator_before_the_input_delay():
    # Z_c/U from the records equals F(s) (ZOH at the plant step) times e^{-j 2 pi f tau}: the
    # excitation is added to the command before the 1 s delay, sample for sample
    scenario, _, result = run("T6 tau 1 s")
    d = result["u_exc"]
    f, h, _ = response(result["t"], d, result["u_c"] + d, result["z_c"], scenario.excitation)
    a_d, b_d = zoh([[0.0, 1.0], [-1.0, -1.4]], [[0.0], [1.0]], 0.01)  # F(s), wn 1, zeta 0.7
    actuator = np.array([np.linalg.solve(np.exp(2j * np.pi * fk * 0.01) * np.eye(2) - a_d,
                                         b_d)[0, 0] for fk in f])
    ratio = h / (actuator * np.exp(-2j * np.pi * f * 1.0))
    assert np.max(np.abs(np.abs(ratio) - 1.0)) < 1e-3
    assert np.degrees(np.max(np.abs(np.angle(ratio)))) < 0.05


def test_the_plant_adds_the_excitation_to_the_command_before_the_delay():
    # an excited plant equals one commanded u_c + d(t_k) at every sample, delay and all
    ex = Excitation("multisine", 0.05, 0.1, 2.0, start=0.3)
    params, inputs = PlantParams(), Inputs()
    state = Plant.equilibrium(320.0, params, inputs)
    excited, commanded, plain = (Plant(params, inputs, tau=0.2, state=state, excitation=e)
                                 for e in (ex, None, None))
    moved = 0.0
    for k in range(300):
        u_c = 0.3 + 0.01 * (k // 5 % 3)  # a 20 Hz staircase
        excited.set_command(u_c)
        plain.set_command(u_c)
        assert excited.input_excitation() == pytest.approx(ex.value(excited.t), abs=1e-15)
        commanded.set_command(u_c + ex.value(commanded.t))
        for plant in (excited, commanded, plain):
            plant.step()
        assert excited.state.z_c == pytest.approx(commanded.state.z_c, abs=1e-12)
        moved = max(moved, abs(excited.state.z_c - plain.state.z_c))
    assert moved > 1e-3


@pytest.mark.slow
def test_the_chirp_identifies_the_same_margins():
    # the benchmark's signal: a linear sweep, analysed in one window with the decay after it
    scenario = get_scenario(T6)
    chirp = Excitation("chirp", 0.005, 0.01, 1.0, start=10.0, duration=400.0)
    scenario = dataclasses.replace(scenario, duration=510.0, excitation=chirp)
    identified = identify_run(simulate(scenario), chirp)
    m = margins(identified)
    a = margins(analytic_response(scenario, np.geomspace(0.01, 1.0, 2000)))
    for name in ("gm_db", "pm_deg", "delay_margin", "s_max"):
        assert getattr(m, name) == pytest.approx(getattr(a, name), rel=0.01), (m, a)


@pytest.mark.parametrize("controller", [PIParams(), L1Params()])
def test_the_delay_margin_is_the_delay_at_which_the_linearised_loop_loses_stability(controller):
    # the analytic delay margin (PI 3.72 s, L1 0.80 s: why the paper's 1 s delay destabilises
    # the unmodified L1 loop) brackets the whole-period delays where a pole leaves the circle
    f = np.geomspace(0.01, 1.0, 2000)
    dm = margins(LoopResponse(f, loop_transfer(controller, 0.0, f))).delay_margin
    T = 0.05
    assert loop_poles(controller, math.floor(dm / T) * T).radius < 1.0
    assert loop_poles(controller, math.ceil(dm / T) * T).radius > 1.0


@pytest.mark.parametrize(("K", "theta"), [(0.5, 1.0), (2.0, 1.0)])
def test_margins_of_an_integrator_with_a_delay(K, theta):
    # L(s) = K e^{-s theta}/s: f_c = K/2 pi, PM = 90 deg - K theta; ∠L = -180 deg at
    # f = 1/(4 theta) where GM = 20 log10(pi/(2 K theta)); K theta > pi/2 is unstable
    f = np.geomspace(0.01, 1.0, 4000)
    s = 2j * np.pi * f
    m = margins(LoopResponse(f, K * np.exp(-s * theta) / s))
    pm = 90.0 - math.degrees(K * theta)
    assert m.f_c == pytest.approx(K / (2.0 * math.pi), rel=1e-4)
    assert m.pm_deg == pytest.approx(pm, abs=0.01)
    assert m.f_gm == pytest.approx(1.0 / (4.0 * theta), rel=1e-4)
    assert m.gm_db == pytest.approx(20.0 * math.log10(math.pi / (2.0 * K * theta)), abs=1e-3)
    assert m.delay_margin == pytest.approx(max(math.radians(pm), 0.0) / K, abs=1e-3)
    assert m.s_max == pytest.approx(np.max(np.abs(1.0 / (1.0 + K * np.exp(-s * theta) / s))))


def test_a_predictor_delay_lifts_the_gain_again_and_the_margins_read_the_first_crossover():
    # aggressive_9 at T6 with a 0.5 s input delay and tau_0 = 0.45 s: |L| falls through 1
    # near 0.11 Hz,
    # rises above 1 again near 0.37 Hz and falls near 0.45 Hz, its phase passing -360 deg in
    # between. The margins are the first crossover's (PM = 180 deg + ∠L there, in (0, 180)),
    # and the delay margin is where the linearised loop loses stability with extra delay
    scenario = get_scenario(T6)
    ov = {"plant": {"tau": 0.5}, "controller": {"controller_type": "l1", "tau_0": 0.45,
                                                "design": "aggressive_9"}}
    f = np.geomspace(0.01, 1.0, 2000)
    m = margins(analytic_response(scenario, f, ov))
    L = analytic_response(scenario, f, ov).L
    phase = np.degrees(np.unwrap(np.angle(L)))
    crossings = np.flatnonzero(np.diff(np.sign(np.abs(L) - 1.0)))
    assert len(crossings) == 3 and phase[crossings[1]] > -360.0 > phase[crossings[2]]
    assert f[crossings[0]] <= m.f_c <= f[crossings[0] + 1]
    at_c = analytic_response(scenario, np.array([m.f_c]), ov).L[0]
    assert abs(at_c) == pytest.approx(1.0, abs=1e-3)
    assert m.pm_deg == pytest.approx(180.0 + math.degrees(np.angle(at_c)), abs=0.05)
    assert 0.0 < m.pm_deg < 90.0
    rig = Rig(scenario, ov)
    ctl, plant = rig.controller, rig.plant

    def radius(tau: float) -> float:
        return loop_poles(ctl.controller.params, tau, ctl.r_eff, ctl.T, plant.plant.params,
                          plant.plant.inputs, rig.estimator.estimator.params,
                          plant.plant.dt).radius

    T = ctl.T
    assert radius(0.5 + math.floor(m.delay_margin / T) * T) < 1.0
    assert radius(0.5 + math.ceil(m.delay_margin / T) * T) > 1.0


def test_a_loop_whose_phase_passes_minus_360_deg_before_its_crossover_is_unstable():
    # L(s) = k e^{-s theta}/(s (s + a)), |L| = 1 at w_c = 2 rad/s: ∠L(w_c) = -90 deg -
    # atan(w_c/a) - w_c theta = -497.2 deg, so PM = -317.2 deg (folded, it would read
    # +42.8 deg and a 0.37 s delay margin); ∠L crosses -180 deg with |L| > 1: unstable, no
    # delay margin. GM: the phase crossing -180 deg - 360 deg m nearest 0 dB, from
    # atan(w/a) + w theta = pi/2 + 2 pi m
    a, w_c, theta = 1.0, 2.0, 3.0
    k = w_c * math.hypot(w_c, a)
    f = np.geomspace(0.01, 1.0, 4000)
    s = 2j * np.pi * f
    m = margins(LoopResponse(f, k * np.exp(-s * theta) / (s * (s + a))))
    pm = 90.0 - math.degrees(math.atan(w_c / a) + w_c * theta)
    assert pm == pytest.approx(-317.2, abs=0.05)
    assert m.f_c == pytest.approx(w_c / (2.0 * math.pi), rel=1e-4)
    assert m.pm_deg == pytest.approx(pm, abs=0.01)
    assert m.delay_margin == 0.0
    gains = []
    for n in range(3):
        w = brentq(lambda w, n=n: math.atan(w / a) + w * theta - math.pi / 2 - 2 * math.pi * n,
                   1e-6, 2.0 * math.pi)
        gains.append((-20.0 * math.log10(k / (w * math.hypot(w, a))), w / (2.0 * math.pi)))
    gm, f_gm = min(gains, key=lambda g: abs(g[0]))
    assert gains[0][0] < 0.0  # |L| > 1 where ∠L = -180 deg
    assert m.gm_db == pytest.approx(gm, abs=1e-3) and m.f_gm == pytest.approx(f_gm, rel=1e-4)


def test_margins_without_crossings_in_the_band():
    f = np.geomspace(0.01, 1.0, 100)
    m = margins(LoopResponse(f, 0.1 / (1.0 + 2j * np.pi * f)))  # |L| < 1, ∠L > -90 deg
    assert math.isnan(m.pm_deg) and math.isnan(m.delay_margin) and m.gm_db == math.inf


def test_multisine_and_chirp_signals():
    ms = Excitation("multisine", 0.005, 0.01, 1.0, start=100.0)
    assert len(ms.lines) == 100 and ms.lines[0] == 0.01 and ms.lines[-1] == 1.0
    t = np.arange(0.0, 400.0, 0.01)
    d = ms.value(t)
    assert not np.any(d[t < 100.0])
    assert np.max(np.abs(d)) == pytest.approx(0.005, rel=2e-3)  # the peak is the amplitude
    np.testing.assert_allclose(ms.value(t[t >= 100.0] + 100.0), d[t >= 100.0], atol=1e-12)
    assert ms.value(150.0) == d[15000]  # a float for a float
    seeded = Excitation("multisine", 0.005, 0.01, 1.0, seed=3)
    assert seeded.value(1.0) == Excitation("multisine", 0.005, 0.01, 1.0, seed=3).value(1.0)
    assert seeded.value(1.0) != Excitation("multisine", 0.005, 0.01, 1.0).value(1.0)
    chirp = Excitation("chirp", 0.01, 0.01, 1.0, start=5.0, duration=100.0)
    c = chirp.value(t)
    assert not np.any(c[(t < 5.0) | (t > 105.0)]) and np.max(np.abs(c)) == pytest.approx(0.01)
    crossings = np.diff(np.signbit(c[(t > 95.0) & (t < 105.0)])).sum()  # near f_max at the end
    assert crossings == pytest.approx(2 * 10 * 0.95, rel=0.1)


def scenario_text(excitation: str) -> str:
    return f"name: x\nduration: 100\nexcitation:\n{excitation}"


@pytest.mark.parametrize(("spec", "message"), [
    ("  kind: sweep\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n",
     r"demo.yaml:4: excitation.kind: expected one of \['multisine', 'chirp'\], got 'sweep'"),
    ("  kind: multisine\n  f_min: 0.01\n  f_max: 1.0\n",
     r"demo.yaml:4: excitation: missing required key 'amplitude'"),
    ("  kind: multisine\n  amplitude: -0.005\n  f_min: 0.01\n  f_max: 1.0\n",
     r"demo.yaml:5: excitation.amplitude: must be in \(0, 0.5\]"),
    ("  kind: multisine\n  amplitude: small\n  f_min: 0.01\n  f_max: 1.0\n",
     r"excitation.amplitude: expected a number, got 'small'"),
    ("  kind: multisine\n  amplitude: 0.005\n  f_min: 1.0\n  f_max: 0.01\n",
     r"demo.yaml:7: excitation.f_max: must be above f_min = 1.0 Hz"),
    ("  kind: multisine\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n  period: 50\n",
     r"excitation.period: must be at least 1/f_min = 100 s"),
    ("  kind: multisine\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n  seed: -1\n",
     r"excitation.seed: expected an integer >= 0"),
    ("  kind: chirp\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n",
     r"excitation.duration: a chirp needs its sweep time"),
    ("  kind: chirp\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n  duration: 50\n"
     "  seed: 1\n", r"excitation.seed: only for a multisine"),
    ("  kind: multisine\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n  start: 100\n",
     r"demo.yaml:8: excitation.start: 100.0 s is not within the run \[0, 100.0\)"),
    ("  kind: multisine\n  amplitude: 0.005\n  f_min: 0.01\n  f_max: 1.0\n  phase: 0\n",
     r"excitation.phase: unknown key"),
    ("  multisine\n", r"demo.yaml:4: excitation: expected a mapping"),
])
def test_a_bad_excitation_is_refused_with_file_line_and_key(spec, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(scenario_text(spec), "demo.yaml", NODE_SPECS)


def test_an_excitation_above_the_plants_nyquist_frequency_is_refused():
    with pytest.raises(ValueError, match="below the plant's Nyquist frequency 50 Hz"):
        PlantRuntime(excitation=Excitation("multisine", 0.005, 10.0, 60.0))


def test_the_margin_scenarios_parse_with_their_excitation():
    for name, amplitude in ((T6, 0.005), (T7, 0.0005)):  # the benchmark's amplitudes
        ex = get_scenario(name).excitation
        assert (ex.kind, ex.amplitude, ex.f_min, ex.f_max) == ("multisine", amplitude, 0.01, 1.0)
