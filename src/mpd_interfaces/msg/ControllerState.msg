# Internal state of the choke controller (L1 adaptive: state predictor + adaptive estimates),
# one per control step, for logging and validation.

# header.stamp: simulation time of the measurement the control step was computed from.
std_msgs/Header header

# Plant sample index (TopsideMeasurement.step) of the measurement used in this control step.
uint64 step

# Bottomhole pressure reference r [bar].
float64 r
# Bottomhole pressure fed back to the controller p_bit_fb [bar] (estimate or truth).
float64 p_bit_fb
# State predictor output p_hat_bit [bar].
float64 p_bit_hat
# Adaptive estimate of the input gain omega_hat [bar/s per unit choke opening].
float64 omega_hat
# Adaptive estimate of the state parameter theta_hat [1/s].
float64 theta_hat
# Adaptive estimate of the matched disturbance sigma_hat [bar/s].
float64 sigma_hat
# Lumped adaptive uncertainty estimate used by the control law eta_hat [bar/s].
float64 eta_hat
# Commanded choke opening u_c [-], 0..1 (same as the published ChokeCommand.u_c).
float64 u_c
# Source of p_bit_fb: "estimate" (BottomholeEstimate) or "truth" (BottomholeTruth).
string feedback
# Name of the active control law, e.g. "l1", "pi".
string law
