# An alarm raised or cleared by a rig node: stale inputs, the operating window, a safe hold.
# Published on change only (raise, clear), so a recording shows when each condition began
# and ended.

uint8 WARN = 1
uint8 ERROR = 2

# header.stamp: sim time at which the alarm was raised or cleared.
std_msgs/Header header

# Node that raised it, e.g. "controller".
string node
# What it is about, e.g. "topside_stale", "p_bit_above_fracture", "p_bit_est_below_pore",
# "safe_hold".
string code
# WARN or ERROR.
uint8 level
# True when raised, false when cleared.
bool active
# The quantity that tripped it, in its unit (bar for pressures, s for ages); NaN if none.
float64 value
# The limit it crossed, same unit; NaN if none.
float64 limit
# Human-readable explanation.
string message
