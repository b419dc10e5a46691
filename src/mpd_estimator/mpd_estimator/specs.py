"""The estimator's parameter table (ParamSpec, defaults from EstimatorParams), as the node
declares it: trusted drill-string data, gains, filters, bounds, telemetry."""

from __future__ import annotations

from mpd_common.parameters import ParamSpec
from mpd_common.validation import INPUT_SPECS

from .params import EstimatorParams

_D = EstimatorParams()

CORE = (
    ParamSpec("beta_d", _D.beta_d, "drill-string bulk modulus (trusted)", "bar", 1000.0, 50000.0),
    ParamSpec("V_d", _D.V_d, "drill-string volume (trusted)", "m^3", 1.0, 500.0),
    ParamSpec("M_d", _D.M_d, "drill-string density per metre (trusted)", "bar s^2/m^3",
              100.0, 1e5),
    ParamSpec("F_d", _D.F_d, "drill-string friction factor (trusted)", "bar s^2/m^6",
              1000.0, 1e7),
    ParamSpec("rho_d", _D.rho_d, "drill-string mud density (trusted)", "bar s^2/m^2",
              0.005, 0.025),
    ParamSpec("h_bit", _D.h_bit, "true vertical depth of the bit", "m", 100.0, 10000.0),
    ParamSpec("g", _D.g, "gravitational acceleration", "m/s^2", 9.7, 9.9, read_only=True),
    ParamSpec("k1", _D.k1, "predictor gain k1 of (2a)", "m^3/s/bar", 1e-6, 10.0),
    ParamSpec("gamma_1", _D.gamma_1, "update gain Gamma_1 of (3a)", "m^3/s^2/bar", 1e-6, 1e3),
    ParamSpec("k2", _D.k2, "predictor gain k2 of (2b)", "bar s/m^3", 1.0, 1e8),
    ParamSpec("gamma_2", _D.gamma_2, "update gain Gamma_2 of (3b)", "bar/m^3", 1.0, 1e10),
    ParamSpec("c1", _D.c1, "bandwidth of the low-pass filter C_1(s) on q_bit (4a)", "rad/s",
              0.01, 200.0),
    ParamSpec("c2", _D.c2, "bandwidth of the low-pass filter C_2(s) on zeta (4b)", "rad/s",
              0.01, 200.0),
    ParamSpec("q_bit_min", _D.q_bit_min, "projection lower bound on q_bit_hat", "m^3/s",
              -0.1, 0.0),
    ParamSpec("q_bit_max", _D.q_bit_max, "projection upper bound on q_bit_hat", "m^3/s",
              0.001, 1.0),
    ParamSpec("zeta_min", _D.zeta_min, "projection lower bound on zeta_hat", "bar", -100.0,
              500.0),
    ParamSpec("zeta_max", _D.zeta_max, "projection upper bound on zeta_hat", "bar", 10.0, 1e4),
    ParamSpec("proj_eps", _D.proj_eps, "relative width of the projection boundary layer", "",
              0.01, 0.99),
)

OTHER = (
    ParamSpec("sample_time", 0.01, "estimator sample time; equals the plant's dt", "s",
              0.001, 0.1, read_only=True),
    ParamSpec("telemetry_correction", True, "remove the drill-string model bias with the slow "
              "bottomhole telemetry (beyond the paper; false reproduces the paper)"),
    ParamSpec("telemetry_blend_time", 20.0, "time constant over which a new telemetry bias "
              "correction is blended in", "s", 0.1, 600.0),
    ParamSpec("reset", False, "set true to re-initialise the estimator from the next "
              "measurement (reads false again once done)"),
    ParamSpec("topside_timeout", 1.0, "sim time without a top-side sample after which the "
              "estimate is invalid (alarm topside_stale); after such a gap the estimator "
              "re-initialises from the next sample", "s", 0.05, 60.0),
    ParamSpec("warmup_time", 2.0, "after a (re)initialisation mid-run (restart, reset, gap) "
              "the estimate is marked invalid for this long while the adaptive states "
              "converge; the controller holds meanwhile", "s", 0.0, 60.0),
    ParamSpec("telemetry_history", 120.0, "how far back estimates are kept to compare with a "
              "telemetry sample at its downhole time", "s", 1.0, 3600.0, read_only=True),
)

SPECS = {s.name: s for s in CORE + OTHER + INPUT_SPECS}
CORE_NAMES = tuple(s.name for s in CORE)

#: parameters whose defaults come from the well file (mpd_common.well): parameter -> entry.
#: The drill-string data are what the estimator trusts: a different value is a deliberately
#: different model, reported by the node.
WELL = {
    "beta_d": "drill_string.beta", "V_d": "drill_string.volume", "M_d": "drill_string.M",
    "F_d": "drill_string.F", "rho_d": "drill_string.rho", "h_bit": "h_bit", "g": "g",
    "sample_time": "sample_time",
    "p_envelope_min": "sensors.p_envelope_min", "p_envelope_max": "sensors.p_envelope_max",
    "q_max": "sensors.q_max", "flow_tolerance": "sensors.flow_tolerance",
    "future_tolerance": "sensors.future_tolerance",
}
