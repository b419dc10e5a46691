# Periodic status of the rig simulation runner (clock / time keeping).

# header.stamp: simulation time at which the status was published.
std_msgs/Header header

# Current plant sample index.
uint64 step
# Current simulation time [s].
float64 sim_time
# Measured real-time factor [-]: simulated seconds per wall-clock second.
float64 real_time_factor
# Requested time scale [-]: simulated seconds per wall-clock second; 0 = lock-step (as fast as
# all nodes have processed each step).
float64 time_scale
# Time keeping mode, e.g. "scaled" or "lockstep".
string time_mode
# True while the simulation is running (false when paused or finished).
bool running
# True while simulated time is held (plant parameter `paused`, or `pause_at` reached).
bool paused
