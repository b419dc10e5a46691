# How far an observer (monitor, recorder) has got through the rig's sample streams.
# In lock-step the plant holds time while an observer lags more than `observer_max_lag`
# steps behind, so a slow observer never loses a sample from a deep queue.

# header.stamp: sim time of the newest top-side sample the observer has taken.
std_msgs/Header header

# Node name of the observer.
string node
# Plant step of the newest top-side sample the observer has taken.
uint64 step
# Messages the observer has taken so far, on all topics.
uint64 received
