"""The graph contract: topic and service names, QoS and message field tables shared by every
node of the hover graph, the recorder, the player and the tools (docs/node_graph.md).

The names import without rclpy (the offline tools read bags with them); the QoS profiles are
built from rclpy on first use.
"""

from __future__ import annotations

#: the defaults every node and the launcher share (node parameters ``insect``, ``steps_per_wingbeat``)
DEFAULT_INSECT = "hoverfly"
DEFAULT_STEPS_PER_WINGBEAT = 64

NAMESPACE = "/insect"
TOPIC_CLOCK = "/clock"
TOPIC_KINEMATICS = f"{NAMESPACE}/wing_kinematics"
TOPIC_LOADS = f"{NAMESPACE}/aero_loads"
TOPIC_STATE = f"{NAMESPACE}/body_state"
TOPIC_EVENTS = f"{NAMESPACE}/disturbance_events"
TOPIC_ODOM = f"{NAMESPACE}/odom"
TOPIC_WRENCH = f"{NAMESPACE}/aero_wrench"
TOPIC_CONTROL = f"{NAMESPACE}/flight_control"
TOPIC_TF = "/tf"
TOPIC_TF_STATIC = "/tf_static"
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



def _qos_profiles() -> dict:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return {
        # Lock-step traffic: reliable, keep-all (a reliable keep-last writer may overwrite
        # samples a slow reader - e.g. the recorder - has not acknowledged; keep-all makes the
        # writer wait).
        "LOCKSTEP_QOS": QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.VOLATILE),
        # Reports that a late subscriber should still get (the latest derivative-based modes).
        "LATCHED_QOS": QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                  reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.TRANSIENT_LOCAL),
        # Services of the graph (both sides: the server and every client). rclpy's default
        # service QoS keeps the last 10 requests and responses: a burst of calls overwrites
        # requests before the server takes them and responses before the client does (measured:
        # 10-23 of 200 answered). Keep-all makes the request and the response writers wait.
        "SERVICE_QOS": QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                                  reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.VOLATILE),
    }


def __getattr__(name: str):
    """``LOCKSTEP_QOS``, ``LATCHED_QOS`` and ``SERVICE_QOS``, built once on first access (PEP 562)."""
    if name in ("LOCKSTEP_QOS", "LATCHED_QOS", "SERVICE_QOS"):
        globals().update(_qos_profiles())
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
