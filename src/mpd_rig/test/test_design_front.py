"""The design front's pure parts: the sweep grid, the front, the target verdicts."""

from mpd_rig.design.front import TARGETS, front, grid, misses


def test_grid_is_every_combination_over_the_base():
    designs = grid({"a_m": -0.15, "k": -0.1}, {"k": [-0.05, -0.09], "a_r": [-0.2, -0.3]})
    assert designs == [{"a_m": -0.15, "k": k, "a_r": a} for k in (-0.05, -0.09)
                       for a in (-0.2, -0.3)]


def _rec(s6, s7, dm, settle):
    return {"t6_s_max": s6, "t7_s_max": s7, "t6_delay_margin": dm, "step_settle": settle}


def test_front_keeps_the_designs_no_other_beats_on_all_three():
    records = [_rec(1.8, 1.7, 1.6, 16.0),   # on the front
               _rec(1.9, 1.7, 1.5, 16.5),   # beaten by the first on every axis
               _rec(3.3, 3.0, 0.5, 14.8),   # the fastest step: on the front
               _rec(1.5, 2.1, 2.0, 20.0)]   # worst S_max 2.1 but the longest delay margin
    assert front(records) == [0, 2, 3]


def test_misses_names_the_targets_missed_and_the_pi_comparison():
    fig = {"t6_s_max": 2.1, "t6_pm_deg": 40.0, "t6_delay_margin": 1.2, "step_settle": 16.0,
           "kick_u_min": 0.0, "kick_peak_error": 2.0}
    out = misses(fig, {"kick": 1.9})
    assert out == ["T6: S_max ≤ 2.0", "kick: command ≥ 0.05",
                   "kick: peak |p_bit − r| 2.000 above the PI's 1.900"]
    assert misses({"t6_s_max": float("nan")}) == ["T6: S_max ≤ 2.0"]
    assert {t.figure for t in TARGETS} >= {"t6_s_max", "t7_s_max", "t7_pm_deg",
                                           "envelope_s_max_near"}


def test_a_target_is_missed_by_a_non_finite_figure():
    upper = next(t for t in TARGETS if t.figure == "t6_s_max")
    assert upper.met(2.0) and not upper.met(2.01) and not upper.met(float("nan"))
    lower = next(t for t in TARGETS if t.figure == "t6_pm_deg")
    assert lower.met(35.0) and not lower.met(34.9)


def test_the_pump_drop_axis_counts_passes_and_wins_against_the_pi():
    import numpy as np
    from mpd_rig.design.front import pump_drop_figures

    l1 = {"ok": np.array([True, True, False, True]), "iae": np.array([10.0, 30.0, 5.0, 8.0]),
          "iae_event": np.array([1.0, 2.0, 9.0, 3.0])}
    pi = {"ok": np.zeros(4, bool), "iae": np.array([20.0, 20.0, 20.0, 8.0]),
          "iae_event": np.array([4.0, 4.0, 4.0, 4.0])}
    assert pump_drop_figures(l1, pi) == {"pump_drop_plants": 4, "pump_drop_pass": 0.75,
                                         "pump_drop_win": 0.625, "pump_drop_win_event": 0.75}
    fig = pump_drop_figures(l1, pi)
    assert misses(fig) == ["Monte Carlo pump drop: L1 pass ≥ 99 %",
                           "Monte Carlo pump drop: lower IAE than the PI on ≥ 90 % of the plants"]
