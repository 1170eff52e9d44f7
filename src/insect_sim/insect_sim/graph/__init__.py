"""The ROS ring: graph contract, node process start-up, conversions, launcher."""
