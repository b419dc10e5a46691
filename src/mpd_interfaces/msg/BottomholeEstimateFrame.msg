# The bottomhole state estimator's output (observer + filters, eqs. 2-5) for the samples of
# one TopsideFrame: one estimate per top-side sample, oldest first, in the same order. The
# newest estimate is the last element of every array; header.stamp is its time.
# Units: pressure in bar, flow in m^3/s, time in s.

# header.stamp: simulation time of the newest sample (t[-1]).
std_msgs/Header header

# Plant sample index (TopsideFrame.step) of the measurement each estimate was computed from.
uint64[] step
# Simulation time of that measurement [s].
float64[] t
# Measured choke pressure p_choke [bar] of that top-side sample, as the estimator received it:
# a controller that scales its input by p_choke (the L1's input_scaling sqrt_dp) takes it
# from here and needs no top-side subscription. Empty in frames of bags recorded before
# 2026-12-24.
float64[] p_choke

# Filtered bottomhole pressure estimate p_bar_bit [bar] (includes p_bit_correction).
float64[] p_bit_est
# Filtered bit flow estimate q_bar_bit [m^3/s].
float64[] q_bit_est
# Filtered estimate of the unknown lumped pressure term zeta_bar [bar].
float64[] zeta_est
# Unfiltered bit flow estimate q_hat_bit [m^3/s].
float64[] q_bit_hat
# Unfiltered estimate of the unknown lumped pressure term zeta_hat [bar].
float64[] zeta_hat
# Observer output error xi_hat_1 - p_pump [bar].
float64[] p_pump_err
# Observer flow residual xi_hat_2 - q_hat_bit [m^3/s].
float64[] q_bit_residual
# Telemetry-based bias correction already included in p_bit_est [bar] (0 if none).
float64[] p_bit_correction
# Age of the last telemetry sample used [s] (t - its sample_stamp); NaN if none used yet.
float64[] telemetry_age

# True when the estimate is usable for feedback (observer initialised, inputs finite).
bool[] valid
# Short human-readable status of the newest estimate, e.g. "ok", "warming up after a
# re-initialisation", "rejected input: ...".
string status
