# A scheduled parameter change of a scenario (e.g. pump flow step, kick, reference change),
# applied by the target node through its own ROS parameter.

# header.stamp: simulation time at which the event was issued.
std_msgs/Header header

# Simulation time at which to apply the change; zero (sec = 0, nanosec = 0) = immediately.
builtin_interfaces/Time stamp_apply

# Name of the target node, e.g. "plant", "estimator", "controller".
string node
# Name of the parameter to change on the target node, e.g. "q_pump".
string parameter
# New value as YAML scalar text, e.g. "0.004", "true", "l1".
string value
# Duration of a linear ramp from the current to the new value [s]; 0 = step change.
float64 ramp_time
# Origin of the event, e.g. the scenario file name or "operator".
string source
# Free-text description of the event.
string note
