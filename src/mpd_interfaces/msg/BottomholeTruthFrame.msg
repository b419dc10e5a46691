# The true (simulated, undelayed) bottomhole state of one frame's plant samples, on a debug
# topic for validation and for the decoupled (truth-feedback) controller mode. Not available on
# a real rig. Same samples, same order as the TopsideFrame of the same period (the truth
# is published also while the fault injection topside_dropout withholds the top side).
# Units: pressure in bar, flow in m^3/s, time in s.

# header.stamp: simulation time of the newest sample (t[-1]).
std_msgs/Header header

# Plant sample index of each sample, same numbering as TopsideFrame.step.
uint64[] step
# Simulation time of each sample [s].
float64[] t
# True bottomhole (bit) pressure p_bit [bar].
float64[] p_bit
# True flow rate through the bit q_bit [m^3/s].
float64[] q_bit
