"""Test helper (a real reader process on the real bus): a reliable body-state subscriber of the
graph's lock-step QoS, for a test to kill mid-run (a dead reader the dynamics node waits for at
the end) or to stall (a slow reader that falls behind the writer's history).

    python test/bus_tools/reader.py --name dead_reader --announce-step K
    python test/bus_tools/reader.py --name slow_reader --announce-step K --stall --last-step N

It prints ``at K`` once it has a body state of step K or later and keeps reading until killed.
Run it with a Fast DDS profile of a long participant lease (LONG_LEASE_PROFILE) and the others
keep its reader matched, unacknowledging, for that long after it is killed.

With ``--stall`` it stops taking at step K: it stays in that state's callback (its participant
alive, Fast DDS still receiving into the reader's history) until SIGUSR1, then reads on. With
``--last-step N`` it prints ``got C states, steps 0..N in order`` (or what it got instead) when
the state of step N comes.
"""
from __future__ import annotations

import argparse
import sys

def long_lease_profile(udp_loopback_only: bool = False) -> str:
    """A Fast DDS default participant profile with a 300 s lease: peers keep a killed
    participant's endpoints matched for that long (Fast DDS 3 XML profiles,
    rtps/builtin/discovery_config). ``udp_loopback_only``: UDPv4 over 127.0.0.1 and no
    shared-memory transport (transport_descriptors, interfaceWhiteList, useBuiltinTransports)."""
    transports = rtps = ""
    if udp_loopback_only:
        transports = """
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>"""
        rtps = """
        <userTransports><transport_id>udp_loopback</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>"""
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com">
  <profiles>{transports}
    <participant profile_name="long_lease" is_default_profile="true">
      <rtps>{rtps}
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


LONG_LEASE_PROFILE = long_lease_profile()

def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--name", required=True)
    parser.add_argument("--announce-step", type=int, required=True)
    parser.add_argument("--stall", action="store_true", help="stop taking at the announced step until SIGUSR1")
    parser.add_argument("--last-step", type=int, default=None, help="report the states seen when this step comes")
    args = parser.parse_args(argv)
    import signal
    import time

    import rclpy
    from rclpy.experimental import EventsExecutor

    from insect_msgs.msg import BodyState
    from insect_sim.graph.contract import LOCKSTEP_QOS, TOPIC_STATE, qualified
    from insect_sim.graph.endpoints import LateSubscription
    rclpy.init()
    node = rclpy.create_node(args.name)
    announced, steps, resumed = [], [], []
    signal.signal(signal.SIGUSR1, lambda *_: resumed.append(True))

    def on_state(msg):
        steps.append(msg.step_index)
        if msg.step_index >= args.announce_step and not announced:
            announced.append(msg.step_index)
            print(f"at {msg.step_index}", flush=True)
            while args.stall and not resumed:      # the signal's handler runs between the sleeps
                time.sleep(0.05)
            if args.stall:
                print(f"resumed at {msg.step_index}", flush=True)
        if msg.step_index == args.last_step:
            in_order = steps == list(range(args.last_step + 1))
            print(f"got {len(steps)} states, " + (f"steps 0..{args.last_step} in order" if in_order else
                  f"not steps 0..{args.last_step} in order (first {steps[:3]}, last {steps[-3:]})"), flush=True)
    # created once the writer is known, as the graph's nodes do (graph/endpoints.LateSubscription)
    late = LateSubscription(node, BodyState, qualified(TOPIC_STATE), on_state, LOCKSTEP_QOS)  # noqa: F841
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
    return 0


if __name__ == "__main__":
    sys.exit(main())
