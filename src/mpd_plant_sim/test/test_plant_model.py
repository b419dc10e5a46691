"""The plant model against independent statements of it: eq. (1) written out, RK4's order,
the orifice law's two pieces, the steady state at the ends of the valve travel, the runtime
parameter and input changes, the measurements, and a batch of wells against single runs."""

import math

import numpy as np
import pytest
from mpd_plant_sim.hydraulics import DP_LIN, choke_flow, orifice_root, steady_state
from mpd_plant_sim.params import Inputs, PlantParams
from mpd_plant_sim.plant import Plant, PlantState

P = PlantParams()
# every parameter distinct, so that a swapped or dropped one shows
ODD = PlantParams(beta_d=13000.0, beta_a=15000.0, V_d=27.0, V_a=95.0, M_d=5600.0, M_a=1800.0,
                  F_d=160000.0, F_a=21000.0, rho_d=1300e-5, rho_a=1200e-5, h_bit=1900.0,
                  g=9.81, p_0=1.5, K_c=4.7e-3, actuator_wn=1.3, actuator_zeta=0.6)
ODD_IN = Inputs(q_pump=0.011, q_back=0.0025, q_res=0.0007, Va_dot=0.0004)


def _eq1(p, i, x, u):
    """Eq. (1) with the orifice choke and F(s), written out from the paper and docs/model.md."""
    p_pump, p_choke, q_bit, z, zdot = x
    dp = p_choke - p.p_0
    root = math.sqrt(dp) if dp > DP_LIN else max(dp, 0.0) / math.sqrt(DP_LIN)
    q_choke = p.K_c * min(max(z, 0.0), 1.0) * root
    q_ann = q_bit + i.q_res
    return (
        p.beta_d / p.V_d * (i.q_pump - q_bit),
        p.beta_a / p.V_a * (q_bit + i.q_res + i.q_back - i.Va_dot - q_choke),
        (p_pump - p_choke - p.F_a * q_ann * abs(q_ann) - p.F_d * q_bit * abs(q_bit)
         + (p.rho_d - p.rho_a) * p.g * p.h_bit) / (p.M_a + p.M_d),
        zdot,
        p.actuator_wn ** 2 * (u - z) - 2.0 * p.actuator_zeta * p.actuator_wn * zdot,
    )


@pytest.mark.parametrize("x, u", [
    ((95.0, 70.0, 0.0105, 0.4, 0.02), 0.45),
    ((80.0, 90.0, -0.004, 1.3, -0.1), 0.9),  # reversed flow, valve state beyond its travel
    ((60.0, 1.52, 0.002, -0.1, 0.0), 0.0),  # near p_0: the secant, valve shut
])
def test_right_hand_side_is_eq_1(x, u):
    plant = Plant(ODD, ODD_IN, state=PlantState(*x))
    f = plant._derivative_function()
    np.testing.assert_allclose(f(*x, u), _eq1(ODD, ODD_IN, x, u), rtol=1e-12, atol=1e-15)


def _manoeuvre(dt, substeps, seconds=6.0):
    plant = Plant(P, Inputs(), dt=dt, substeps=substeps)
    plant.set_command(0.1)
    for _ in range(int(round(seconds / dt))):
        plant.step()
    return np.array(plant._x)


def test_integration_is_fourth_order():
    # halving the step cuts the error about 16-fold (RK4); a lower-order scheme only 2-8-fold
    ref = _manoeuvre(0.5, 64)
    scale = np.array([1.0, 1.0, 1e-3, 0.1, 0.1])  # bar, bar, m³/s, 1, 1/s
    e1 = np.max(np.abs(_manoeuvre(0.5, 2) - ref) / scale)
    e2 = np.max(np.abs(_manoeuvre(0.5, 4) - ref) / scale)
    assert e1 > 1e-8
    assert 11.0 < e1 / e2 < 22.0


def test_state_that_blows_up_raises():
    plant = Plant(P, Inputs(), dt=50.0)  # far outside RK4's stability region
    plant.set_command(0.0)
    with pytest.raises(FloatingPointError, match=r"^plant state became non-finite at t = "):
        for _ in range(200):
            plant.step()


def test_defaults_and_immutable_state():
    plant = Plant(P, Inputs())
    assert (plant.dt, plant.substeps, plant.delay.tau) == (0.01, 1, 0.0)
    assert plant.t0 == plant.t == 0.0
    with pytest.raises(AttributeError):
        plant.state.p_pump = 0.0
    with pytest.raises(AttributeError):
        plant.state.z_c = 0.0


def test_time_counts_samples_from_t0():
    plant = Plant(P, Inputs(), dt=0.02, t0=5.0)
    assert plant.t == 5.0
    for _ in range(3):
        plant.step()
    assert plant.k == 3 and plant.t == pytest.approx(5.06)


def test_rejects_bad_steps():
    with pytest.raises(ValueError, match=r"^plant sample time dt must be positive, got 0.0$"):
        Plant(P, Inputs(), dt=0.0)
    with pytest.raises(ValueError, match=r"^plant sample time dt must be positive"):
        Plant(P, Inputs(), dt=math.inf)
    with pytest.raises(ValueError, match=r"^substeps must be >= 1, got 0$"):
        Plant(P, Inputs(), substeps=0)
    assert Plant(P, Inputs(), substeps=1).substeps == 1


def test_command_is_clamped_and_must_be_finite():
    plant = Plant(P, Inputs())
    plant.set_command(1.4)
    assert plant.u_c == 1.0
    plant.set_command(-0.3)
    assert plant.u_c == 0.0
    with pytest.raises(ValueError, match=r"^choke command must be finite, got nan$"):
        plant.set_command(math.nan)
    assert plant.u_c == 0.0


def test_starts_at_rest_at_its_initial_state():
    plant = Plant(P, Inputs())
    s = plant.state
    assert plant.u_c == s.z_c and s.z_c_dot == 0.0 and plant.q_bit == Inputs().q_pump
    assert plant.delay.value(10.0) == s.z_c  # the delay line starts at the opening
    assert plant.p_bit == pytest.approx(320.0)


def test_opening_is_clamped_to_the_valve_travel():
    # F(s) with ζ = 0.7 overshoots a step to fully open by about 5 %
    plant = Plant(P, Inputs())
    plant.set_command(1.0)
    beyond, opening = 0.0, 0.0
    for _ in range(800):
        plant.step()
        beyond = max(beyond, plant.state.z_c)
        opening = max(opening, plant.opening)
        assert plant.topside().z_c == plant.opening
    assert beyond > 1.01 and opening == 1.0


def test_topside_measurements():
    plant = Plant(ODD, ODD_IN, state=PlantState(95.0, 70.0, 0.0105, 0.4, 0.0))
    top = plant.topside()
    assert top.p_pump == 95.0 and top.p_choke == 70.0
    assert top.q_pump == ODD_IN.q_pump and top.q_back == ODD_IN.q_back
    assert top.q_choke == pytest.approx(ODD.K_c * 0.4 * math.sqrt(70.0 - ODD.p_0))
    assert top.z_c == 0.4


def test_parameter_and_input_changes_apply_from_the_next_step():
    plant = Plant(P, Inputs())
    plant.step()
    base = plant.state
    plant.params = P.replace(K_c=2.0 * P.K_c)  # twice the choke flow: the choke pressure drops
    assert plant.params.K_c == 2.0 * P.K_c
    plant.step()
    assert plant.state.p_choke < base.p_choke - 0.01  # about 0.02 bar in one step
    other = Plant(P, Inputs())
    other.step()
    other.inputs = Inputs(q_pump=0.02)
    assert other.inputs.q_pump == 0.02
    other.step()
    assert other.state.p_pump > base.p_pump + 0.01  # about 0.05 bar in one step
    assert other.topside().q_pump == 0.02


def test_orifice_law_pieces():
    # the square root above DP_LIN, its secant through 0 below, nothing below 0
    assert DP_LIN == 0.05
    assert orifice_root(0.1) == pytest.approx(math.sqrt(0.1))
    assert orifice_root(4.0) == 2.0
    assert orifice_root(0.025) == pytest.approx(0.025 / math.sqrt(0.05))
    assert orifice_root(0.0) == 0.0 and orifice_root(-3.0) == 0.0
    assert choke_flow(0.5, P.p_0 + 0.025, P) == pytest.approx(
        P.K_c * 0.5 * 0.025 / math.sqrt(0.05))


def test_orifice_law_batch_equals_scalar():
    dp = np.array([-3.0, -1e-3, 0.0, 1e-3, 0.025, 0.0499, 0.0501, 0.1, 4.0, 80.0])
    with np.errstate(all="raise"):
        roots = orifice_root(dp)
        flows = choke_flow(np.array([-0.2, 0.3, 0.3, 0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 1.4]),
                           dp + P.p_0, P)
    np.testing.assert_array_equal(roots, [orifice_root(float(v)) for v in dp])
    z = [0.0, 0.3, 0.3, 0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0]
    np.testing.assert_allclose(flows, [P.K_c * zi * orifice_root(float(v))
                                       for zi, v in zip(z, dp, strict=True)], rtol=1e-12)
    np.testing.assert_array_equal(flows, [choke_flow(zi, float(v) + P.p_0, P)
                                          for zi, v in zip(z, dp, strict=True)])


# a well with binary-exact numbers: the steady state at the ends of the valve travel is exact
EXACT = PlantParams(F_a=1.0, F_d=1.0, rho_a=1.0, rho_d=1.0, g=1.0, h_bit=1.0, K_c=0.5, p_0=1.0)


def test_equilibrium_may_use_the_whole_valve_travel():
    # fully open: q_choke = 1, p_choke − p_0 = 4 ⇒ z_c = 1 / (0.5 · 2) = 1
    inputs = Inputs(q_pump=0.25, q_back=0.75, q_res=0.0)
    p_pump, p_choke, z_c = steady_state(6.0625, 0.25, inputs, EXACT)
    assert (p_choke, z_c) == (5.0, 1.0)
    assert p_pump == 6.0625 + 0.0625 - 1.0
    # shut: no flow leaves through the choke (the annulus takes it all)
    inputs = Inputs(q_pump=0.25, q_back=0.0, q_res=0.0, Va_dot=0.25)
    assert steady_state(6.0625, 0.25, inputs, EXACT)[2] == 0.0


def test_no_equilibrium_at_or_just_above_p_0():
    inputs = Inputs(q_pump=0.25, q_back=0.75, q_res=0.0)
    ex = EXACT.replace(p_0=0.95)  # p_0 + DP_LIN = 1.0 exactly
    for p_bit in (2.0625, 2.0625 - 0.03, 2.0625 - 0.3):  # p_choke = 1.0, 0.97, 0.7
        with pytest.raises(ValueError, match=r"^no equilibrium: p_choke = \S+ bar is at or "
                                             r"below p_0$"):
            steady_state(p_bit, 0.25, inputs, ex)
    with pytest.raises(ValueError, match=r"^no equilibrium at p_bit = 330.0 bar, q_bit = \S+ m³/s: "
                                         r"it needs choke opening \S+, outside \[0, 1\]$"):
        steady_state(330.0, 0.04, Inputs(q_pump=0.04), P)


def test_batch_equilibrium_fails_if_any_run_has_none():
    batch = P.replace(K_c=np.array([P.K_c, P.K_c / 4.0]))  # the second one needs z_c > 1
    with pytest.raises(ValueError, match="outside"):
        steady_state(320.0, 0.01, Inputs(), batch)
    batch = P.replace(K_c=np.array([P.K_c / 4.0, P.K_c]))
    with pytest.raises(ValueError, match="outside"):
        steady_state(320.0, 0.01, Inputs(), batch)
    batch = P.replace(F_a=np.array([P.F_a, 2e6]))  # the second one: p_choke below p_0
    with pytest.raises(ValueError, match="below p_0"):
        steady_state(320.0, 0.01, Inputs(), batch)


def test_batch_of_wells_equals_single_runs():
    # the Monte Carlo draws: per-run F_a, ρ_a, β_a, M_a, actuator ζ and input delay τ
    per_run = {"F_a": [18000.0, 20800.0, 24000.0], "rho_a": [1.22e-2, 1.25e-2, 1.28e-2],
               "beta_a": [11000.0, 14000.0, 17000.0], "M_a": [1500.0, 1700.0, 1900.0],
               "actuator_zeta": [0.5, 0.7, 1.0]}
    tau = [0.0, 0.35, 0.8]
    batch = Plant(P.replace(**{k: np.array(v) for k, v in per_run.items()}), Inputs(),
                  tau=np.array(tau))
    singles = [Plant(P.replace(**{k: v[n] for k, v in per_run.items()}), Inputs(), tau=tau[n])
               for n in range(3)]
    for k in range(600):
        if k % 50 == 0:
            u = 0.15 + 0.5 * ((k // 50) % 3) / 2.0
            for pl in [batch, *singles]:
                pl.set_command(u)
        for pl in [batch, *singles]:
            pl.step()
        if k % 25 == 0:
            for n, pl in enumerate(singles):
                np.testing.assert_allclose([x[n] for x in batch._x], pl._x, rtol=1e-12,
                                           atol=1e-15)
                assert batch.p_bit[n] == pytest.approx(pl.p_bit, rel=1e-12)
                assert batch.topside().q_choke[n] == pytest.approx(pl.topside().q_choke,
                                                                   rel=1e-12)
