# ROS 2 parameters of the hover graph, for every insect (docs/node_graph.md lists every
# parameter; a parameter not set here has the node's default). The insect is a parameter:
#   ros2 launch insect_sim hover.launch.py insect:=dronefly
#   ros2 run insect_sim dynamics_node --ros-args --params-file config/hover.yaml -p insect:=dronefly
# For your own insect, give the path of its YAML file (format: src/insect_aero/insect_aero/data/insects/).
# The sections match a node of that name in any namespace ("/**/NAME": a plain "NAME" matches only
# the root namespace, so a graph launched in /insect or /hf would run on code defaults).
/**:
  ros__parameters:
    insect: hoverfly
    steps_per_wingbeat: 64
    # none, uniform[:K] or local[:K[:N]] (docs/physics.md); trim, loads and the estimator's reference A
    inflow: none
/**/wing_kinematics:
  ros__parameters:
    load_mode: midpoint
    lead_wingbeats: 1       # wingbeats published ahead of the stroboscopic state
    min_subscribers: 1
    controlled: false          # true: apply the flight controller's inputs (docs/control.md §6)
/**/aero:
  ros__parameters:
    # blade_element or paper_derivatives (the paper's Table 3; paper insects only)
    aero: blade_element
    load_mode: midpoint
    min_subscribers: 1
/**/dynamics:
  ros__parameters:
    aero: blade_element
    load_mode: midpoint
    max_steps: 0
    min_state_subscribers: 2
    min_clock_subscribers: 0
    min_other_subscribers: 1
    standard_topics_every_n_steps: 4
    max_velocity_disturbance_nd: 0.05
    max_rate_disturbance_nd: 0.05
    max_pitch_disturbance_rad: 0.2
/**/stability_estimator:
  ros__parameters:
    aero: blade_element
    method: stroboscopic
    convergence_tolerance: 0.01
    min_events: 4
    identification_range_nd: 0.02
    controlled: false          # true (with a flight controller): the closed loop, with its law parameters (docs/node_graph.md)
/**/flight_controller:        # ros2 run insect_sim flight_controller (with wing_kinematics controlled: true)
  ros__parameters:
    design: paper
    plant: wingbeat
    delay_wingbeats: 1
    input_weight_scale: 100.0
    input_limit_deg: 10.0
