"""Timing a lock-step run from outside (benchmarks of the node graph): a watcher of the
stroboscopic state, the body state the dynamics node publishes once per wingbeat (phase 0).

It reads the step index of each message, so the steps timed are those between the first and the
last state it saw, whichever it missed. It reads once per wingbeat rather than every ``/clock``:
a reader of every step would wake this process every step and take CPU from the graph it
times (measured: ~300 µs of CPU per step in this process with a ``/clock`` reader).
:func:`with_extra_clock_subscriber` makes the dynamics node wait for it, by name.
"""

from __future__ import annotations

import dataclasses
import time

#: the watcher's node name (the dynamics node waits for its subscription by this name)
WATCH_NODE = "bench_clock_watch"


class ClockWatch:
    """Wall times and step indices of the first and the last stroboscopic state seen from this
    process (the graph in the default namespace)."""

    def __init__(self):
        import threading
        self.first = self.last = None
        self.first_step = self.last_step = None
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._ready = threading.Event()
        self._step_at = None

    def _on_state(self, data: bytes) -> None:
        now = time.perf_counter()
        step = self._step_at(data)
        if self.first is None:
            self.first, self.first_step = now, step
        self.last, self.last_step = now, step
        self.count += 1

    def _make_node(self, context):
        import rclpy

        from insect_msgs.msg import BodyState
        from insect_sim.graph.cdr import FlatLayout
        from insect_sim.graph.contract import LOCKSTEP_QOS, TOPIC_STROBE, qualified
        layout = FlatLayout(BodyState)
        index = layout.index("step_index")
        self._step_at = lambda data: layout.decode(data)[index]
        node = rclpy.create_node(WATCH_NODE, context=context)
        # subscribed at once: the dynamics node waits for it by name before step 0
        self._subscription = node.create_subscription(BodyState, qualified(TOPIC_STROBE), self._on_state,
                                                      LOCKSTEP_QOS, raw=True)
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

    @property
    def steps(self) -> int:
        """Lock-step steps between the first and the last state seen (0 if fewer than two)."""
        return 0 if self.first_step is None else self.last_step - self.first_step


def with_extra_clock_subscriber(specs):
    """The dynamics node waits for the watcher's subscription by name (a count could be made up
    by another reader on the domain)."""
    from insect_sim.graph.contract import TOPIC_STROBE
    out = []
    for spec in specs:
        argv = list(spec.argv)
        for i, arg in enumerate(argv):
            if arg.startswith('required_subscribers:=[') and spec.ends_run:
                argv[i] = f"{arg[:-1]}, '{TOPIC_STROBE}={WATCH_NODE}']"
        out.append(dataclasses.replace(spec, argv=tuple(argv)))
    return out
