"""The linearised sampled loop (mpd_rig.analysis.linear_loop): the delay claim as a pole,
checked against the simulated loop it linearises; its transfer through the Schur form against
a direct solve."""

import numpy as np
import pytest
from mpd_l1_controller.designs import design_values
from mpd_l1_controller.params import L1Params
from mpd_l1_controller.pi import PIParams
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant
from mpd_rig.analysis.linear_loop import _SampledLoop, loop_model, loop_poles
from mpd_rig.analysis.margins import analytic_response, identify_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario


@pytest.mark.parametrize(("design", "tau", "tau_0", "unstable"), [
    ("aggressive_9", 0.0, 0.0, False), ("aggressive_9", 1.0, 0.0, True),
    ("aggressive_9", 1.0, 0.9, False), ("paper", 1.0, 0.0, True), ("paper", 1.0, 0.9, False),
    ("default", 0.0, 0.0, False), ("default", 1.0, 0.0, False), ("default", 1.0, 0.9, False)])
def test_a_fast_design_is_unstable_with_the_unmodified_delay_only(design, tau, tau_0, unstable):
    # the paper's delay claim holds for the paper's design and for aggressive_9; the default,
    # with its delay margin above 1 s, survives the unmodified 1 s delay
    poles = loop_poles(L1Params(**design_values(design), tau_0=tau_0), tau)
    assert (poles.radius > 1.0) == unstable, str(poles)
    assert poles.neutral == 2  # u δω̂ + p δθ̂ + δσ̂ = 0 leaves the loop unchanged


@pytest.mark.slow
@pytest.mark.parametrize(("design", "faster"), [("aggressive_9", 1.08), ("gentle", 1.0)])
def test_unstable_pole_is_the_simulated_limit_cycle(design, faster):
    # the pole outside the unit circle has the frequency of the oscillation the rig shows:
    # gentle 0.506 rad/s against 0.498; aggressive_9's limit cycle, clipped at the closed
    # choke for a larger part of each period, runs 8 % faster than its pole (0.805 against
    # 0.743 rad/s); each within 2 % of that
    poles = loop_poles(L1Params(**design_values(design)), 1.0)
    res = simulate(get_scenario("paper_delay_unmodified"), {"controller": {"design": design}})
    t, p = res["t"], res["p_bit"]
    late = t >= 300.0
    x = p[late] - np.mean(p[late])
    ups = t[late][1:][(x[:-1] < 0.0) & (x[1:] >= 0.0)]
    omega = 2.0 * np.pi / np.mean(np.diff(ups))
    assert omega / poles.frequency == pytest.approx(faster, rel=0.02)


def test_estimator_in_the_loop_lowers_the_delay_margin():
    # the estimator's lag adds to the delay (aggressive_9: |z| 1.00412 with the true p_bit
    # fed back, 1.00649 with p̄_bit), so the analysis keeps it in the loop
    fast = L1Params(**design_values("aggressive_9"))
    assert loop_poles(fast, 1.0, estimator=None).radius < loop_poles(fast, 1.0).radius


@pytest.mark.slow
def test_a_delay_between_periods_is_the_plant_s_delay_line():
    # τ = 0.33 s is 33 plant samples (6 periods and 3 samples): identified from a T6 run with
    # that delay, the loop transfer equals the linearised one at every line (as the whole-period
    # delays of test_margins.py, within 0.5 % and 0.1 deg); a sample more or less moves the
    # phase by 3.6 deg at 1 Hz. (τ off the 10 ms grid delays the command by whole samples and
    # the excitation, d(t − τ), by τ itself: the records then differ from the loop by the rest.)
    scenario = get_scenario("bench_t6_margins_nominal")
    ov = {"plant": {"tau": 0.33}}
    identified = identify_run(simulate(scenario, ov), scenario.excitation)
    ratio = identified.L / analytic_response(scenario, identified.f, ov).L
    assert np.max(np.abs(np.abs(ratio) - 1.0)) < 0.005
    assert np.degrees(np.max(np.abs(np.angle(ratio)))) < 0.1
    for tau in (0.32, 0.34):
        other = identified.L / analytic_response(scenario, identified.f, {"plant": {"tau": tau}}).L
        assert np.degrees(np.max(np.abs(np.angle(other)))) > 1.0, tau
    with pytest.raises(ValueError, match="finite and >= 0"):
        loop_poles(L1Params(), -0.01)


def test_a_faster_adaptation_needs_omega_hat_at_its_bound_with_the_compensated_delay():
    # the paper's structure with the gains of its first design (twice the adaptation rate),
    # unstable at the nominal ω̂ = ω_0, stable only where ω̂ ran to its projection bound −2.4
    # in the simulated run
    fast = L1Params.paper(gamma_sigma=3.0, gamma_theta=3.0 / 340.0 ** 2,
                          gamma_omega=0.3 / 0.36 ** 2, tau_0=0.9)
    assert loop_poles(fast, 1.0).radius > 1.0
    assert loop_poles(fast.replace(omega_0=-2.45), 1.0).radius < 1.0
    assert loop_poles(L1Params.paper(tau_0=0.9), 1.0).radius < 1.0  # its shipped gains need none


def _transmission_line_modes(p: PlantParams, inputs: Inputs, p_bit: float,
                             guesses_hz: tuple[float, ...]) -> list[complex]:
    """Modes s (1/s) of the continuous well linearised at p_bit (bar): per path the lossy line
    (series R' + sρ/A, shunt sA/β, R' = 2 F q₀/L), the pump a flow source, the choke its
    resistance 2 (p_choke − p_0)/q_choke at the annulus top; the roots of Y_d + Y_a = 0 at
    the bit, each from a lossless guess, by Newton's method."""
    eq = Plant.equilibrium(p_bit, p, inputs)
    r_choke = 2.0 * (eq.p_choke - p.p_0) / (inputs.q_pump + inputs.q_res + inputs.q_back)

    def line(M, V, F, beta, q0, s):
        g = np.sqrt((2.0 * F * q0 + s * M) * s * V / beta)  # γL
        return g, (2.0 * F * q0 + s * M) / g  # γL and Z = (R' + sL')/γ, one branch

    def char(s, loss):
        gd, zd = line(p.M_d, p.V_d, loss * p.F_d, p.beta_d, inputs.q_pump, s)
        ga, za = line(p.M_a, p.V_a, loss * p.F_a, p.beta_a, inputs.q_pump + inputs.q_res, s)
        r = za / r_choke if loss else 0.0
        return (np.sinh(gd) / zd * za * (np.cosh(ga) + r * np.sinh(ga))
                + np.cosh(gd) * (r * np.cosh(ga) + np.sinh(ga)))

    def newton(s, loss):
        for _ in range(60):
            h = 1e-7 * abs(s)
            step = char(s, loss) / ((char(s + h, loss) - char(s, loss)) / h)
            s -= step
            if abs(step) < 1e-12:
                return s
        raise AssertionError(f"no root near {s}")

    return [newton(newton(2j * np.pi * f, 0.0), 1.0) for f in guesses_hz]


def test_the_distributed_loop_carries_the_acoustic_modes():
    # a PI of negligible gain on the true p_bit: the loop's poles are the plant's, and on the
    # distributed plant those are the frictional line's modes (0.074 Hz ζ 0.56, 0.146 Hz
    # ζ 0.19, 0.221 Hz ζ 0.19), not a lumped model re-lifted onto the grid every period
    plant, inputs = PlantParams(model="distributed", segments=20), Inputs()
    poles = loop_poles(PIParams(kp=-1e-7), 0.0, plant=plant, estimator=None)
    z = poles.poles[np.abs(poles.poles) > 1e-9]  # at 0: the stored command, replaced every period
    s_loop = np.log(z.astype(complex)) / poles.T
    for s in _transmission_line_modes(plant, inputs, 340.0, (0.0735, 0.1466, 0.2206)):
        nearest = s_loop[np.argmin(np.abs(s_loop - s))]
        assert abs(nearest) == pytest.approx(abs(s), rel=0.01), (s, nearest)
        assert -nearest.real / abs(nearest) == pytest.approx(-s.real / abs(s), abs=0.01)


def test_pi_on_the_distributed_plant_is_unstable_only_through_the_estimate():
    # the estimator inverts the lumped drill string (p̄_bit ≈ (1 + R_d C_d s + M_d C_d s²)
    # p_pump): +11, +21, +28 dB at the first three modes, fed back at the choke, an antinode
    # of the odd ones; the true p_bit keeps the PI stable
    plant = PlantParams(model="distributed", segments=20)
    estimated = loop_poles(PIParams(), 0.0, plant=plant)
    assert estimated.radius > 1.0, str(estimated)
    assert loop_poles(PIParams(), 0.0, plant=plant, estimator=None).radius < 1.0
    assert loop_poles(PIParams(), 0.0).radius < 1.0  # and on the Kaasa plant with it


def test_the_schur_transfer_equals_the_solve_at_each_frequency():
    params = L1Params()
    f = np.geomspace(0.01, 1.0, 37)
    A, B, C = _SampledLoop(params, 0.1, 340.0, 0.05, None, None, None, 0.01).jacobians()
    g = np.array([C @ np.linalg.solve(np.exp(2j * np.pi * fk * 0.05) * np.eye(len(B)) - A, B)
                  for fk in f])
    model = loop_model(params, 0.1, estimator=None)
    assert np.allclose(model.transfer(f), g, rtol=1e-9, atol=0.0)
    assert np.allclose(model.loop(f), -g / (1.0 + g), rtol=1e-9, atol=0.0)
    assert model.poles().neutral == 2
