# A bottomhole sample delivered to the surface by (slow, delayed) mud-pulse telemetry.
# Units: pressure in bar, flow in m^3/s.

# header.stamp: simulation time at which the sample ARRIVED at the surface.
std_msgs/Header header

# Simulation time at which the sample was taken downhole (header.stamp - transmission delay).
builtin_interfaces/Time sample_stamp

# Telemetry frame sequence number, increments by one per transmitted sample.
uint32 sequence

# Bottomhole (bit) pressure p_bit [bar] at sample_stamp.
float64 p_bit
# Flow rate through the bit q_bit [m^3/s] at sample_stamp.
float64 q_bit
