# The top-side (surface) measurements of one control period, published by the plant as one
# frame: every plant sample (100 Hz by default) since the previous frame, oldest first. The
# frame ends at the sample of the controller's next control instant (the first sample at or
# after it), or after the plant's frame_period when no control instant is pending. The
# newest sample is the last element of every array; header.stamp is its time.
# Units follow the paper: pressure in bar, flow in m^3/s, time in s. All arrays have the same
# length (>= 1); sample i of the frame is (step[i], t[i], p_pump[i], ...).

# header.stamp: simulation time of the newest sample (t[-1]); header.frame_id unused.
std_msgs/Header header

# Plant sample period dt [s]; sample `step` is taken at t = step * dt.
float64 dt

# Plant sample index of each sample (consecutive: step[i + 1] = step[i] + 1).
uint64[] step
# Simulation time of each sample [s] (= step * dt).
float64[] t

# Pump (standpipe) pressure p_pump [bar].
float64[] p_pump
# Choke (upstream of the MPD choke) pressure p_choke [bar].
float64[] p_choke
# Main mud pump flow rate q_pump [m^3/s].
float64[] q_pump
# Flow through the MPD choke q_choke [m^3/s].
float64[] q_choke
# Back-pressure pump flow rate q_back [m^3/s].
float64[] q_back
# Measured actual choke opening z_c [-], 0 = closed, 1 = fully open.
float64[] z_c
# The choke's set-point u_c [-] as the choke controller (PLC) holds it: the last command
# applied, before the input delay. A restarted controller starts from it without a bump.
float64[] u_c_held
# Number of bottomhole telemetry words (BottomholeTelemetry) the plant has published up to and
# including this sample. A consumer that has received fewer waits for them before using the
# sample, which makes the order of the two topics deterministic.
uint32[] telemetry_count
