"""Process supervisor for the hover node graph (no ROS import: it starts, watches and stops
node processes).

Each node runs in its own process (``python -m <module> --ros-args ...``). The launcher forwards
SIGINT/SIGTERM to every child, stops the others when one dies unexpectedly (and says which, with
its exit code and last output lines), and ends the run when the dynamics node finishes (it owns
the simulated time and exits after ``max_steps``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field

from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY
from insect_sim.graph.contract import DEFAULT_STEPS_PER_WINGBEAT
from insect_stability.online_estimator import DEFAULT_METHOD


@dataclass(frozen=True)
class NodeSpec:
    name: str
    argv: tuple[str, ...]
    #: the run is over when this node exits with code 0 (the dynamics node)
    ends_run: bool = False
    #: stopped last (the recorder must see everything the others published)
    stop_last: bool = False


def ros_param(name: str, value) -> tuple[str, str]:
    """``-p name:=value`` with the value quoted as YAML so strings stay strings."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float)):
        text = repr(value)
    else:
        text = "'" + str(value).replace("'", "''") + "'"
    return ("-p", f"{name}:={text}")


def node_command(module: str, params: dict, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    argv = [sys.executable, "-m", module, *extra, "--ros-args"]
    for key, value in params.items():
        argv.extend(ros_param(key, value))
    return tuple(argv)


@dataclass
class _Child:
    spec: NodeSpec
    process: subprocess.Popen
    tail: deque = field(default_factory=lambda: deque(maxlen=15))
    reader: threading.Thread | None = None


@dataclass(frozen=True)
class LaunchResult:
    exit_code: int
    message: str
    exit_codes: dict


class Launcher:
    """Start the nodes, supervise them, stop them cleanly."""

    def __init__(self, specs: list[NodeSpec], env: dict | None = None, echo=None,
                 stop_timeout_s: float = 10.0):
        self.specs = list(specs)
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        self.echo = echo if echo is not None else (lambda line: print(line, file=sys.stderr, flush=True))
        self.stop_timeout_s = stop_timeout_s
        self.children: list[_Child] = []
        self._signal: int | None = None

    # ------------------------------------------------------------------ processes
    def _read(self, child: _Child) -> None:
        for raw in child.process.stdout:
            line = raw.rstrip("\n")
            if "RTPS_TRANSPORT_SHM" in line:     # Fast DDS shared-memory port noise after a crash
                continue
            child.tail.append(line)
            self.echo(f"[{child.spec.name}] {line}")

    def start(self) -> None:
        for spec in self.specs:
            proc = subprocess.Popen(spec.argv, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, text=True, bufsize=1, start_new_session=True)
            child = _Child(spec, proc)
            child.reader = threading.Thread(target=self._read, args=(child,), daemon=True)
            child.reader.start()
            self.children.append(child)

    def _install_signals(self):
        """Catch SIGINT/SIGTERM to forward them (only possible from the main thread; a launcher
        run from another thread is stopped with :meth:`stop` or ``request_stop``)."""
        if threading.current_thread() is not threading.main_thread():
            return {}

        def handler(signum, _frame):
            self._signal = signum
        return {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}

    def request_stop(self, signum: int = signal.SIGINT) -> None:
        """Ask a running :meth:`run` to stop every node, as if ``signum`` had arrived."""
        self._signal = signum

    def stop(self, children=None) -> None:
        """SIGINT the children (the recorder last), wait, then SIGKILL what is left."""
        children = self.children if children is None else children
        first = [c for c in children if not c.spec.stop_last]
        last = [c for c in children if c.spec.stop_last]
        for group in (first, last):
            for c in group:
                if c.process.poll() is None:
                    c.process.send_signal(signal.SIGINT)
            deadline = time.monotonic() + self.stop_timeout_s
            for c in group:
                try:
                    c.process.wait(timeout=max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    self.echo(f"[launcher] {c.spec.name} did not stop within {self.stop_timeout_s} s: killed")
                    c.process.kill()
                    c.process.wait()
        for c in children:
            if c.reader is not None:
                c.reader.join(timeout=2.0)

    def run(self, on_poll=None, timeout_s: float | None = None) -> LaunchResult:
        """Start, supervise until the run ends (or a node dies, or a signal), stop; the result's
        exit code is 0 for a completed run, 1 if a node died, 130/143 on SIGINT/SIGTERM."""
        previous = self._install_signals()
        started = time.monotonic()
        try:
            self.start()
            message = ""
            code = 0
            while True:
                if self._signal is not None:
                    code = 128 + self._signal
                    message = f"stopped by {signal.Signals(self._signal).name}"
                    break
                finished = [c for c in self.children if c.process.poll() is not None]
                ended = [c for c in finished if c.spec.ends_run and c.process.returncode == 0]
                died = [c for c in finished if not (c.spec.ends_run and c.process.returncode == 0)]
                if died:
                    c = died[0]
                    rc = c.process.returncode
                    how = f"killed by {signal.Signals(-rc).name}" if rc < 0 else f"exit code {rc}"
                    last = "\n    ".join(list(c.tail)[-5:])
                    message = f"node {c.spec.name!r} died ({how}); stopping the others" + (
                        f"\n  its last output:\n    {last}" if last else "")
                    code = 1
                    break
                if ended:
                    message = f"run complete ({ended[0].spec.name} finished)"
                    break
                if timeout_s is not None and time.monotonic() - started > timeout_s:
                    message = f"run did not complete within {timeout_s} s"
                    code = 1
                    break
                if on_poll is not None:
                    on_poll()
                time.sleep(0.05)
            self.stop()
            codes = {c.spec.name: c.process.returncode for c in self.children}
            return LaunchResult(code, message, codes)
        finally:
            for s, h in previous.items():
                signal.signal(s, h)


# ---------------------------------------------------------------------- the hover graph
#: relative size of each scripted step: a step in q excites the unstable oscillatory mode most
#: (its eigenvector is dominated by dtheta), so it is smaller to stay in the identification range
SCRIPT_WEIGHTS = {"du_nd": 1.0, "dw_nd": 1.0, "dq_nd": 0.4, "dtheta_rad": 1.0}


def identification_script(steps_per_wingbeat: int, wingbeats_per_segment: int, amplitude_nd: float,
                          lead_wingbeats: int = 1) -> list[dict]:
    """The scripted disturbance sequence of the online identification: from the trim orbit, a
    step in u, w, q and theta in turn, each segment starting back on the orbit."""
    script = []
    for i, (name, weight) in enumerate(SCRIPT_WEIGHTS.items()):
        step = (lead_wingbeats + i * wingbeats_per_segment) * steps_per_wingbeat
        script.append({"at_step": step, "values": {"reset_to_trim": 1, name: weight * amplitude_nd},
                       "description": f"identification segment {i + 1}: {name} = {amplitude_nd}"})
    return script


def hover_graph(insect: str, steps_per_wingbeat: int = DEFAULT_STEPS_PER_WINGBEAT, max_steps: int = 0,
                script=None, record: str | None = None, overwrite: bool = False, estimator: bool = True,
                load_mode: str = DEFAULT_LOAD_STRATEGY, estimator_method: str = DEFAULT_METHOD,
                step_timeout_s: float | None = None, extra_state_subscribers: int = 0) -> list[NodeSpec]:
    """Node specs of the graph: kinematics, aero, dynamics, estimator (and the recorder).

    ``extra_state_subscribers``: further subscribers of the body state (and events) that the
    dynamics node waits for before step 0, e.g. a test or a user's monitor."""
    sim = {"insect": insect, "steps_per_wingbeat": steps_per_wingbeat, "load_mode": load_mode}
    rec = 1 if record else 0
    specs = []
    if record:
        specs.append(NodeSpec("recorder", (sys.executable, "-m", "insect_sim.nodes.recorder_node", record,
                                           *(("--overwrite",) if overwrite else ())), stop_last=True))
    specs.append(NodeSpec("wing_kinematics", node_command(
        "insect_sim.nodes.kinematics_node", {**sim, "min_subscribers": 1 + rec})))
    specs.append(NodeSpec("aero", node_command(
        "insect_sim.nodes.aero_node", {"insect": insect, "min_subscribers": 1 + rec})))
    if estimator:
        specs.append(NodeSpec("stability_estimator", node_command(
            "insect_sim.nodes.estimator_node",
            {"insect": insect, "steps_per_wingbeat": steps_per_wingbeat, "method": estimator_method})))
    dyn = {**sim, "max_steps": max_steps,
           "min_state_subscribers": 1 + int(estimator) + rec + extra_state_subscribers,
           "min_clock_subscribers": 1 + rec, "min_other_subscribers": int(estimator) + rec,
           "min_recorders": rec}
    if step_timeout_s is not None:          # else the node's default
        dyn["step_timeout_s"] = step_timeout_s
    if script:
        dyn["disturbance_script"] = json.dumps(script)
    specs.append(NodeSpec("dynamics", node_command("insect_sim.nodes.dynamics_node", dyn), ends_run=True))
    return specs
