# A parameter change that a node applied (or refused), whichever path it came by: parameter
# service (ros2 param set), event topic, or scenario file. Published so that a recording shows
# what changed, and when.

# header.stamp: simulation time at which the change took effect (or was refused).
std_msgs/Header header

# Node whose parameter changed, e.g. "plant".
string node
# Parameter name, e.g. "q_pump".
string parameter
# Previous value, as YAML text.
string old_value
# New value, as YAML text (empty if refused).
string new_value
# Ramp time over which the new value is approached [s]; 0 = step.
float64 ramp_time
# Path the change came by: "parameter", "event", "scenario", ...
string source
# False if the change was refused; then `reason` says why and nothing changed.
bool accepted
# Why a change was refused (empty when accepted).
string reason
