"""Pure: the body + wing dynamics (no ROS import)."""
