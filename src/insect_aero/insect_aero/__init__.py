"""insect_aero: insect parameters, wing planform, wing kinematics and quasi-steady
blade-element aerodynamics of hovering insects (pure library: numpy and PyYAML, no ROS import).

Its ROS adapter, the aero node, is :mod:`insect_sim.nodes.aero_node` (docs/ARCHITECTURE.md).
"""
