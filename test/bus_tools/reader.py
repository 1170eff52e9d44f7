"""Test helper (a real reader process on the real bus): a reliable body-state subscriber of the
graph's lock-step QoS that a test kills mid-run, so that the dynamics node has a dead reader to
wait for at the end.

    python test/bus_tools/reader.py --name dead_reader --announce-step K

It prints ``at K`` once it has a body state of step K or later and keeps reading until killed.
Run it with a Fast DDS profile of a long participant lease (LONG_LEASE_PROFILE) and the others
keep its reader matched, unacknowledging, for that long after it is killed.
"""
from __future__ import annotations

import argparse
import sys

#: a Fast DDS default participant profile with a 300 s lease: peers keep a killed participant's
#: endpoints matched for that long (Fast DDS 3 XML profiles, rtps/builtin/discovery_config)
LONG_LEASE_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="long_lease" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>300</sec></leaseDuration>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--name", required=True)
    parser.add_argument("--announce-step", type=int, required=True)
    args = parser.parse_args(argv)
    import rclpy
    from rclpy.experimental import EventsExecutor

    from insect_msgs.msg import BodyState
    from insect_sim.graph.contract import LOCKSTEP_QOS, TOPIC_STATE, qualified
    from insect_sim.graph.endpoints import LateSubscription
    rclpy.init()
    node = rclpy.create_node(args.name)
    announced = []

    def on_state(msg):
        if msg.step_index >= args.announce_step and not announced:
            announced.append(msg.step_index)
            print(f"at {msg.step_index}", flush=True)
    # created once the writer is known, as the graph's nodes do (graph/endpoints.LateSubscription)
    late = LateSubscription(node, BodyState, qualified(TOPIC_STATE), on_state, LOCKSTEP_QOS)  # noqa: F841
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
    return 0


if __name__ == "__main__":
    sys.exit(main())
