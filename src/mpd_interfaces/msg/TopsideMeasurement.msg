# Per-sample form, as bags recorded before the frame messages (TopsideFrame, ...) hold it:
# no rig node publishes it any more; mpd-plot, mpd-kpi and mpd-replay read such bags.
# One sample of the topside (surface) instruments of the MPD rig, published by the plant.
# Units follow the paper: pressure in bar, flow in m^3/s, time in s.

# header.stamp: simulation time at which the sample was taken; header.frame_id unused.
std_msgs/Header header

# Plant sample index (0, 1, 2, ...), increments by one per plant sample.
uint64 step

# Pump (standpipe) pressure p_pump [bar].
float64 p_pump
# Choke (upstream of the MPD choke) pressure p_choke [bar].
float64 p_choke
# Main mud pump flow rate q_pump [m^3/s].
float64 q_pump
# Flow through the MPD choke q_choke [m^3/s].
float64 q_choke
# Back-pressure pump flow rate q_back [m^3/s].
float64 q_back
# Measured actual choke opening z_c [-], 0 = closed, 1 = fully open.
float64 z_c
# The choke's set-point u_c [-] as the choke controller (PLC) holds it: the last command
# applied, before the input delay. A restarted controller starts from it without a bump.
float64 u_c_held
# Number of bottomhole telemetry words (BottomholeTelemetry) the plant has published up to and
# including this sample. A consumer that has received fewer waits for them before using this
# sample, which makes the order of the two topics deterministic.
uint32 telemetry_count
