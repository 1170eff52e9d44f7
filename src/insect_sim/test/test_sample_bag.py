"""The sample bag (bags/hoverfly_seg10.mcap): small, documented, recorded from the real graph, and
replayable: `insect-hover play --fast` of its inputs (body states, disturbance events, /clock)
into a real estimator node process makes the estimator publish again exactly the identified
eigenvalues recorded in the bag (the player keeps order and drops nothing)."""
import time
from pathlib import Path

import numpy as np

from insect_sim.cli import analyze_bag as analyze_bag_cli
from insect_sim.recording.bag_io import open_bag
from insect_sim.recording.testing import Children, ros_env

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO / "bags" / "hoverfly_seg10.mcap"
DOMAIN = 47
INPUTS = ("/clock", "/insect/body_state", "/insect/disturbance_events")


def test_sample_bag_is_small_documented_and_from_the_graph():
    assert SAMPLE.stat().st_size < 2_500_000
    readme = (REPO / "bags" / "README.md").read_text()
    assert "insect-hover launch --insect hoverfly --segment-wingbeats 10" in readme
    assert SAMPLE.name in readme
    bag = open_bag(SAMPLE)
    assert bag.finalised and bag.library == "insect_sim recorder"
    for topic in INPUTS + ("/insect/stability/identified", "/insect/stability/derivatives",
                           "/insect/aero_loads", "/insect/wing_kinematics"):
        assert topic in bag.topics, topic
    assert bag.topics["/insect/disturbance_events"].message_count == 4
    assert bag.topics["/insect/stability/identified"].message_count >= 10


class _ReportSubscriber:
    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

        from insect_msgs.msg import StabilityReport
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("test_sample_bag_reports", context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.reports = []
        self.sub = self.node.create_subscription(StabilityReport, "/insect/stability/identified",
                                                 self.reports.append, qos)

    def spin_until(self, predicate, timeout_s: float, what: str):
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, f"timed out after {timeout_s} s waiting for {what}"
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_replay_into_a_real_estimator_reproduces_the_recorded_eigenvalues():
    streams, _bag = analyze_bag_cli.read_streams(SAMPLE)
    recorded = streams.identified
    assert len(recorded) >= 10
    sub = _ReportSubscriber(DOMAIN)
    try:
        with Children(ros_env(DOMAIN)) as children:
            estimator = children.start("-m", "insect_sim.nodes.estimator_node", "--ros-args",
                                       "-p", "insect:=hoverfly", "-p", "steps_per_wingbeat:=64")
            estimator.wait_for_line(r"estimator for hoverfly", timeout_s=30)
            count = getattr(sub.sub, "get_publisher_count", None)
            sub.spin_until(lambda: (count() if count else sub.node.count_publishers(
                "/insect/stability/identified")) >= 1, 15, "the estimator's publisher to match")
            player = children.start("-m", "insect_sim.cli.main", "play", SAMPLE, "--fast", "--topics", *INPUTS,
                                    "--wait-for-subscribers", "1", "--wait-topics", *INPUTS[1:])
            sub.spin_until(lambda: player.popen.poll() is not None, 60, "the player to finish")
            assert player.wait() == 0, player.output()
            sub.spin_until(lambda: len(sub.reports) >= len(recorded), 20,
                           f"{len(recorded)} reports (got {len(sub.reports)})")
            assert estimator.popen.poll() is None, estimator.output()
    finally:
        reports = list(sub.reports)
        sub.close()
    assert len(reports) == len(recorded)
    for live, replayed in zip(recorded, reports):
        stamp = replayed.header.stamp.sec * 1_000_000_000 + replayed.header.stamp.nanosec
        assert stamp == live.stamp_ns
        assert replayed.method == live.method == "stroboscopic"
        assert replayed.n_samples == live.n_samples
        ev = np.array([complex(m.real_uc, m.imag_uc) for m in replayed.modes])
        np.testing.assert_allclose(ev, np.array(live.eigenvalues_uc), rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.array(replayed.a_matrix_nd).reshape(4, 4), live.a_matrix_nd, rtol=0, atol=1e-15)
