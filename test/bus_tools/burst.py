"""Test helper (a real client process on the real bus): a burst of ``inject_disturbance`` calls.

    python test/bus_tools/burst.py client --calls 200 [--default-qos] [--values du_nd=0.001]
    python test/bus_tools/burst.py events --until-step K

``client`` waits for the service, sends every call at once (call_async), waits until each has a
response (or ``--quiet-s`` seconds pass with none arriving) and prints one JSON line:
``{"calls", "responses", "accepted_ids", "rejected_messages"}``. ``--default-qos`` uses rclpy's
default service QoS (keep-last 10) instead of the graph's, to measure what it loses.
``events`` prints every DisturbanceEvent id as JSON lines ``{"event_id", "effective_step"}`` and
``{"step": k}`` once the body state reaches step K, then exits.
"""
from __future__ import annotations

import argparse
import json
import sys
import time


def _client(args) -> int:
    import rclpy
    from rclpy.experimental import EventsExecutor

    from insect_sim.graph.contract import qualified, SERVICE_INJECT, SERVICE_QOS
    from insect_msgs.srv import InjectDisturbance
    names, values = [], []
    for part in args.values.split(","):
        k, v = part.split("=")
        names.append(k)
        values.append(float(v))
    rclpy.init()
    node = rclpy.create_node(args.name)
    kwargs = {} if args.default_qos else {"qos_profile": SERVICE_QOS}
    client = node.create_client(InjectDisturbance, qualified(SERVICE_INJECT), **kwargs)
    executor = EventsExecutor()
    executor.add_node(node)
    if not client.wait_for_service(timeout_sec=600.0):
        print(json.dumps({"error": "no service"}), flush=True)
        return 1
    print("ready", flush=True)
    if args.start_after_step:
        from insect_sim.graph.contract import qualified, LOCKSTEP_QOS, TOPIC_STATE
        from insect_msgs.msg import BodyState
        seen = []
        node.create_subscription(BodyState, qualified(TOPIC_STATE), lambda m: seen.append(m.step_index), LOCKSTEP_QOS)
        while not seen or seen[-1] < args.start_after_step:
            executor.spin_once(timeout_sec=0.05)
    futures = [client.call_async(InjectDisturbance.Request(names=names, values=values, at_step=args.at_step,
                                                           description=f"{args.name} {i}"))
               for i in range(args.calls)]
    last_change, done = time.monotonic(), 0
    while done < len(futures) and time.monotonic() - last_change < args.quiet_s:
        executor.spin_once(timeout_sec=0.05)
        now_done = sum(f.done() for f in futures)
        if now_done != done:
            done, last_change = now_done, time.monotonic()
    results = [f.result() for f in futures if f.done()]
    print(json.dumps({"calls": args.calls, "responses": len(results),
                      "accepted_ids": [r.event_id for r in results if r.accepted],
                      "rejected_messages": sorted({r.message for r in results if not r.accepted})}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _events(args) -> int:
    import rclpy
    from rclpy.experimental import EventsExecutor

    from insect_sim.graph.contract import qualified, LOCKSTEP_QOS, TOPIC_EVENTS, TOPIC_STATE
    from insect_msgs.msg import BodyState, DisturbanceEvent
    rclpy.init()
    node = rclpy.create_node("burst_events")
    last = [-1]

    def on_event(msg):
        print(json.dumps({"event_id": msg.event_id, "effective_step": msg.effective_step}), flush=True)

    def on_state(msg):
        last[0] = msg.step_index
    subs = [node.create_subscription(DisturbanceEvent, qualified(TOPIC_EVENTS), on_event, LOCKSTEP_QOS),
            node.create_subscription(BodyState, qualified(TOPIC_STATE), on_state, LOCKSTEP_QOS)]
    executor = EventsExecutor()
    executor.add_node(node)
    # ready only once matched with the dynamics node's writers: no event can pass by unseen
    while not all(sub.get_publisher_count() >= 1 for sub in subs):
        executor.spin_once(timeout_sec=0.05)
    print("ready", flush=True)
    while last[0] < args.until_step:
        executor.spin_once(timeout_sec=0.05)
    print(json.dumps({"step": last[0]}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def main() -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("client")
    c.add_argument("--name", default="burst_client")
    c.add_argument("--calls", type=int, default=200)
    c.add_argument("--values", default="du_nd=0.0001")
    c.add_argument("--at-step", type=int, default=0)
    c.add_argument("--start-after-step", type=int, default=0)
    c.add_argument("--quiet-s", type=float, default=20.0)
    c.add_argument("--default-qos", action="store_true")
    e = sub.add_parser("events")
    e.add_argument("--until-step", type=int, required=True)
    args = parser.parse_args()
    return _client(args) if args.cmd == "client" else _events(args)


if __name__ == "__main__":
    sys.exit(main())
