"""The default design (mpd_l1_controller.designs) meets its targets
(mpd_rig.design.front.TARGETS): T6/T7 margins of the linearised loop on 2000 frequencies,
the delay margin with τ_0 = 0, the +20 bar step, kick and loss (command range, travel, peak
error against the SIMC PI) and, over Monte Carlo plants in the linearised loop, no unstable
plant and S_max ≤ 2.5 where the delay is known to 0.2 s (the front of ``mpd-design-front``,
docs/results/design_front/, has the whole 150-plant envelope)."""

import numpy as np
import pytest
from mpd_l1_controller.designs import DESIGNS
from mpd_rig.analysis.linear_loop import loop_poles
from mpd_rig.design.front import (
    controller_params,
    disturbance,
    envelope,
    envelope_plants,
    loop_margins,
    step,
)
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario

DESIGN = dict(DESIGNS["default"].values)
#: plants of envelope_plants(150, 1): the first three drawn, the largest S_max for the default
#: design with τ_0 = τ(1 + e) (36: τ 0.9 s, τ_0 0.45 s, ζ 0.93; 70: τ 0.8 s, τ_0 0.5 s, ζ 0.73),
#: the largest with |τ − τ_0| ≤ 0.2 s (98: τ 0.9 s, τ_0 0.8 s, ζ 0.85; 130: τ 0.85 s, τ_0 0.7 s,
#: ζ 0.62) and 122 (τ 0.5 s, τ_0 0.6 s, ζ 0.52: the old default's worst, unstable with τ_0 = 0)
HARD_PLANTS = (0, 1, 2, 36, 70, 98, 130, 122)
@pytest.mark.parametrize("point", ["t6", "t7"])
def test_margins_of_the_linearised_loop(point):
    m = loop_margins(DESIGN, point, 2000)
    assert m.s_max <= 2.0, str(m)
    assert m.gm_db >= 6.0, str(m)
    assert m.pm_deg >= 35.0, str(m)
    if point == "t6":
        assert m.delay_margin > 1.0, str(m)


def test_an_unmodified_1_s_delay_is_stable():
    # the delay margin as a pole: 1 s of input delay with τ_0 = 0 inside the unit circle
    assert loop_poles(controller_params(DESIGN).replace(tau_0=0.0), 1.0).radius < 1.0


@pytest.mark.slow
def test_paper_integrated_with_an_unmodified_1_s_delay_settles():
    # paper_delay_unmodified: paper_integrated with τ = 1 s and τ_0 = 0, 600 s
    run = simulate(get_scenario("paper_delay_unmodified"), {"controller": DESIGN})
    late = (run["t"] >= 500.0) & (run["t"] <= 600.0)
    assert np.ptp(run["p_bit"][late]) < 0.1


def test_step_of_20_bar():
    settle, overshoot = step(DESIGN)
    assert settle <= 25.0
    assert overshoot <= 0.5


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["kick", "loss"])
def test_kick_and_loss_move_the_choke_little_and_beat_the_pi(scenario):
    l1 = disturbance(DESIGN, scenario)
    pi = disturbance({"controller_type": "pi"}, scenario)
    assert l1["travel"] <= 1.2, l1
    assert l1["peak_error"] <= pi["peak_error"], (l1, pi)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["kick", "loss"])
def test_kick_and_loss_keep_the_command_off_the_choke_limits(scenario):
    l1 = disturbance(DESIGN, scenario)
    assert l1["u_min"] >= 0.05 and l1["u_max"] <= 0.95, l1


def _plants():
    drawn = envelope_plants(150, 1)
    return {k: np.asarray(v)[list(HARD_PLANTS)] for k, v in drawn.items()}


@pytest.mark.slow
def test_monte_carlo_envelope_is_stable_in_the_linearised_loop():
    plants = _plants()
    zero = envelope(DESIGN, plants, tau_0_error=False, points=300, tau_max=0.5)
    assert len(zero.tau) >= 2 and not zero.unstable.any(), zero
    mis = envelope(DESIGN, plants, tau_0_error=True, points=300)
    assert not mis.unstable.any(), mis


def test_monte_carlo_envelope_sensitivity_with_a_near_matched_delay():
    mis = envelope(DESIGN, _plants(), tau_0_error=True, points=300)
    near = np.abs(mis.tau - mis.tau_0) <= 0.2 + 1e-9
    assert near.sum() >= 2
    assert mis.s_max[near].max() <= 2.5, mis
