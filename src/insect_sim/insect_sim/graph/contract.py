"""The graph contract: topic and service names, QoS and message field tables shared by every
node of the hover graph, the recorder, the player and the tools (docs/node_graph.md)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

NAMESPACE = "/insect"
TOPIC_CLOCK = "/clock"
TOPIC_KINEMATICS = f"{NAMESPACE}/wing_kinematics"
TOPIC_LOADS = f"{NAMESPACE}/aero_loads"
TOPIC_STATE = f"{NAMESPACE}/body_state"
TOPIC_EVENTS = f"{NAMESPACE}/disturbance_events"
TOPIC_ODOM = f"{NAMESPACE}/odom"
TOPIC_WRENCH = f"{NAMESPACE}/aero_wrench"
TOPIC_TF = "/tf"
TOPIC_IDENTIFIED = f"{NAMESPACE}/stability/identified"
TOPIC_DERIVATIVE_MODES = f"{NAMESPACE}/stability/derivatives"
SERVICE_INJECT = f"{NAMESPACE}/inject_disturbance"
SERVICE_RESET = f"{NAMESPACE}/reset_to_trim"

#: insect_msgs/WingState field -> insect_aero.kinematics.WingAngles attribute
WING_STATE_FIELDS = (("stroke_rad", "stroke"), ("stroke_rate_rad_s", "stroke_rate"),
                     ("stroke_accel_rad_s2", "stroke_accel"), ("pitch_rad", "pitch"),
                     ("pitch_rate_rad_s", "pitch_rate"), ("pitch_accel_rad_s2", "pitch_accel"),
                     ("deviation_rad", "deviation"), ("deviation_rate_rad_s", "deviation_rate"),
                     ("deviation_accel_rad_s2", "deviation_accel"),
                     ("angle_of_attack_rad", "angle_of_attack"))

#: Lock-step traffic: reliable, keep-all (a reliable keep-last writer may overwrite samples a
#: slow reader - e.g. the recorder - has not acknowledged; keep-all makes the writer wait).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Reports that a late subscriber should still get (the latest derivative-based modes).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
