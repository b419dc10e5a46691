# Choke opening command from the controller to the plant's choke actuator.

# header.stamp: simulation time of the measurement the command was computed from.
std_msgs/Header header

# Control modes (values of the field `mode`).
# L1 adaptive control law active.
uint8 MODE_L1=0
# Holding the last command (e.g. feedback invalid).
uint8 MODE_HOLD=1
# Operator-set manual opening.
uint8 MODE_MANUAL=2
# Baseline PI control law active.
uint8 MODE_PI=3

# Plant sample index (TopsideMeasurement.step) of the measurement this command was computed from.
uint64 step

# Commanded choke opening u_c [-], 0 = closed, 1 = fully open (after saturation/rate limit).
float64 u_c
# True if u_c was clipped to the opening limits.
bool saturated
# True if u_c was limited by the maximum opening rate.
bool rate_limited
# Active control mode, one of the MODE_* constants.
uint8 mode
# Name of the control law that produced u_c, e.g. "l1", "pi", "hold", "manual".
string law
# Simulation time of the controller's next control instant. In lock-step the plant advances
# without waiting until the first sample at or after this time; zero if unknown.
builtin_interfaces/Time next_stamp
