"""Visualizer node: publishes the insect's body and wing geometry once, latched, on
``markers`` in its namespace (``/insect/markers`` by default) (visualization_msgs/MarkerArray, insect_sim.graph.markers).

The markers sit in the tf frames the dynamics node moves (``base_link``, ``<side>_wing``) and are
frame-locked, so a viewer draws the flapping and the body motion from ``/tf``: the geometry never
changes and is sent once (transient local: a viewer or recorder that joins later still gets it),
and nothing is added to the lock-step path. Stamp 0 (the start of the run), so a recorder logs it
at a fixed time and two recordings of a run stay identical; the bytes are canonical CDR
(insect_sim.graph.cdr).
"""

from __future__ import annotations

import sys

from rclpy.node import Node
from rclpy.serialization import serialize_message
from visualization_msgs.msg import MarkerArray

from insect_aero.insects import load_insect
from insect_sim.graph.cdr import serialize_canonical
from insect_sim.graph.contract import DEFAULT_NAMESPACE, LATCHED_QOS, TOPIC_MARKERS
from insect_sim.graph.convert import stamp_from_seconds
from insect_sim.graph.markers import marker_array
from insect_sim.graph.process import parameter_value, run_nodes
from insect_sim.graph.sim_setup import declare_frame_prefix, declare_insect

NODE_NAME = "visualizer"


class VisualizerNode(Node):
    def __init__(self, **kwargs):
        # in /insect unless told otherwise (``-r __ns:=/hf`` on the command line wins)
        super().__init__(NODE_NAME, **{"namespace": DEFAULT_NAMESPACE, **kwargs})
        insect_name = declare_insect(self)
        frame_prefix = declare_frame_prefix(self)
        with parameter_value("insect"):
            insect = load_insect(insect_name)
        self._pub = self.create_publisher(MarkerArray, TOPIC_MARKERS, LATCHED_QOS)
        msg = marker_array(insect, stamp_from_seconds(0.0), frame_prefix=frame_prefix)
        self._pub.publish(serialize_canonical(msg, serialize_message))
        self.get_logger().info(f"{insect.name}: body and wing markers on {self._pub.topic_name} "
                               f"({len(msg.markers)} markers, latched)")


def main(args=None) -> int:
    return run_nodes(lambda: [VisualizerNode()], args)


if __name__ == "__main__":
    sys.exit(main())
