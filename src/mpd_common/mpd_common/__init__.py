"""Shared numerics of the MPD rig: projection operator, filter discretisation, units.

Nothing in this package imports rclpy except the :mod:`mpd_common.ros` sub-package.
"""
