# Per-sample form, as bags recorded before the frame messages (TopsideFrame, ...) hold it:
# no rig node publishes it any more; mpd-plot, mpd-kpi and mpd-replay read such bags.
# Output of the bottomhole state estimator (observer + filters), one per topside measurement.
# Units: pressure in bar, flow in m^3/s, time in s.

# header.stamp: simulation time of the measurement the estimate was computed from.
std_msgs/Header header

# Plant sample index (TopsideMeasurement.step) of the measurement this estimate was computed from.
uint64 step

# Filtered bottomhole pressure estimate p_bar_bit [bar] (includes p_bit_correction).
float64 p_bit_est
# Filtered bit flow estimate q_bar_bit [m^3/s].
float64 q_bit_est
# Filtered estimate of the unknown lumped pressure term zeta_bar [bar].
float64 zeta_est
# Unfiltered bit flow estimate q_hat_bit [m^3/s].
float64 q_bit_hat
# Unfiltered estimate of the unknown lumped pressure term zeta_hat [bar].
float64 zeta_hat
# Observer output error xi_hat_1 - p_pump [bar].
float64 p_pump_err
# Observer flow residual xi_hat_2 - q_hat_bit [m^3/s].
float64 q_bit_residual
# Telemetry-based bias correction already included in p_bit_est [bar] (0 if none).
float64 p_bit_correction
# Age of the last telemetry sample used [s] (now - its sample_stamp); NaN if none used yet.
float64 telemetry_age

# True when the estimate is usable for feedback (observer initialised, inputs finite).
bool valid
# Short human-readable status, e.g. "ok", "initialising", "telemetry stale".
string status
