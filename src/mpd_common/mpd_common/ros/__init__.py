"""The thin ROS 2 layer shared by the rig's nodes: topics and QoS, parameters, time, main loop.

This is the only part of mpd_common that imports rclpy.
"""
