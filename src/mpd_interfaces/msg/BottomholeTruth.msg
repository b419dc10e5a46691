# Per-sample form, as bags recorded before the frame messages (TopsideFrame, ...) hold it:
# no rig node publishes it any more; mpd-plot, mpd-kpi and mpd-replay read such bags.
# True (simulated, undelayed) bottomhole state, published by the plant on a debug topic for
# validation and for the decoupled (truth-feedback) controller mode. Not available on a real rig.

# header.stamp: simulation time of the plant sample.
std_msgs/Header header

# Plant sample index, same numbering as TopsideMeasurement.step.
uint64 step

# True bottomhole (bit) pressure p_bit [bar].
float64 p_bit
# True flow rate through the bit q_bit [m^3/s].
float64 q_bit
