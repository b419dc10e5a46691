"""rosbag2 bags: MCAP files, message definitions, older types and layouts, replay."""
