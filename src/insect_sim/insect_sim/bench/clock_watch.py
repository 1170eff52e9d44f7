"""Timing a lock-step run from outside: a /clock watcher (benchmarks of the node graph).

The watcher is one more ``/clock`` subscriber, so :func:`with_extra_clock_subscriber` makes the
dynamics node wait for it too (else it could stand in for a node that has not matched yet).
"""

from __future__ import annotations

import dataclasses
import time


class ClockWatch:
    """Wall times of the first and the last ``/clock`` message, seen from this process."""

    def __init__(self):
        import threading
        self.first = self.last = None
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._ready = threading.Event()

    def _on_clock(self, _msg) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = now
        self.last = now
        self.count += 1

    def _make_node(self, context):
        import rclpy
        from rosgraph_msgs.msg import Clock

        from insect_sim.graph.contract import LOCKSTEP_QOS, TOPIC_CLOCK
        node = rclpy.create_node('bench_clock_watch', context=context)
        # subscribed at once (a LateSubscription here, created from a timer while spin_once ran
        # an EventsExecutor, was in some runs never dispatched: no /clock seen at all); the first
        # /clock messages may be missed (graph/endpoints.py), which the timing does not need
        self._subscription = node.create_subscription(Clock, TOPIC_CLOCK, self._on_clock, LOCKSTEP_QOS, raw=True)
        return node

    def _spin(self) -> None:
        from insect_sim.graph.process import NodeSession
        try:
            with NodeSession(self._make_node) as session:
                self._ready.set()
                while not self._stop.is_set():
                    session.executor.spin_once(timeout_sec=0.05)
        finally:
            self._ready.set()

    def start(self) -> 'ClockWatch':
        self._thread.start()
        self._ready.wait(timeout=10.0)
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    @property
    def seconds(self) -> float | None:
        return None if self.first is None or self.last is None else self.last - self.first


def with_extra_clock_subscriber(specs):
    """The watcher is one more /clock subscriber: make the dynamics node wait for it too (else
    it could stand in for a node that has not matched yet)."""
    out = []
    for spec in specs:
        argv = list(spec.argv)
        for i, arg in enumerate(argv):
            if arg.startswith('min_clock_subscribers:='):
                argv[i] = f'min_clock_subscribers:={int(arg.split(":=", 1)[1]) + 1}'
        out.append(dataclasses.replace(spec, argv=tuple(argv)))
    return out
