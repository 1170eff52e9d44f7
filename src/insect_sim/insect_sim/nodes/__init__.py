"""The ROS 2 nodes of the hover graph: thin adapters from messages to the libraries."""
