"""insect_stability: hovering trim, stability derivatives, system matrix, eigenmodes,
approximate roots, system identification, the offline analysis of a recorded run and its
report (pure library: numpy, scipy, matplotlib; no ROS import).

Its ROS adapter, the estimator node, is :mod:`insect_sim.nodes.estimator_node`
(docs/ARCHITECTURE.md).
"""
