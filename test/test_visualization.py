"""A bag you can watch: a run of the launched graph recorded by its recorder holds the visualizer's
body and wing markers (once, latched, canonical CDR, stamp 0) in the frames of the recorded tf
tree; Foxglove's TypeScript stack (tools/foxglove_check, npm) decodes every message of every topic
and finds the tree complete (and refuses a bag with one spoiled message); `insect-hover render`
draws a GIF of the window asked for, one frame per recorded body pose.

One short run is recorded for the module; it ends by itself after a fixed number of steps (the
deadlines are hang guards only).
"""
from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from insect_sim.graph.contract import TOPIC_CLOSED_LOOP, TOPIC_TF, TOPIC_TF_STATIC, qualified
from insect_sim.graph.contract import TOPIC_MARKERS as MARKERS_NAME, TOPIC_STATE as STATE_NAME
from insect_sim.graph.frames import FRAME_BASE, FRAME_ODOM, WING_SIDES, wing_frame, wing_root_frame
from insect_sim.graph.launcher import Launcher, hover_graph, ros_param
from support.processes import ros_env as ros_env_for
from support.ros_domains import acquire_domain

#: the topics as a bag of the default namespace names them
TOPIC_MARKERS, TOPIC_STATE = qualified(MARKERS_NAME), qualified(STATE_NAME)

REPO = Path(__file__).resolve().parents[1]
CHECK = REPO / "tools" / "foxglove_check"
SPW = 32
WINGBEATS = 6
#: a disturbance after one wingbeat, so the estimator identifies (its reports are plotted)
SCRIPT = [{"at_step": SPW, "values": {"dw_nd": 0.005}}]
STEPS = WINGBEATS * SPW
EVERY = 4                     # standard_topics_every_n_steps (the dynamics node's default)
HANG_GUARD_S = 600.0
EXPECTED_PARENTS = {FRAME_BASE: FRAME_ODOM,
                    **{wing_root_frame(s): FRAME_BASE for s in WING_SIDES},
                    **{wing_frame(s): wing_root_frame(s) for s in WING_SIDES}}


def _node_missing() -> str | None:
    """Why the Foxglove check cannot run here, or None."""
    if shutil.which("node") is None:
        return "node is not installed (the Foxglove TypeScript stack needs Node.js 18+)"
    if not (CHECK / "node_modules" / "@mcap" / "core").is_dir():
        return "tools/foxglove_check/node_modules is missing: run scripts/setup.sh (npm ci) where npm exists"
    return None


@pytest.fixture(scope="module")
def recorded_bag(tmp_path_factory):
    lease = acquire_domain("test_visualization")
    try:
        path = tmp_path_factory.mktemp("viz") / "run.mcap"
        specs = hover_graph("hoverfly", SPW, STEPS, SCRIPT, record=str(path), step_timeout_s=HANG_GUARD_S)
        guards = (*ros_param("startup_timeout_s", HANG_GUARD_S), *ros_param("shutdown_ack_timeout_s", HANG_GUARD_S))
        specs = [dataclasses.replace(s, argv=s.argv + guards) if s.name == "dynamics" else s for s in specs]
        assert "visualizer" in {s.name for s in specs}
        result = Launcher(specs, env=ros_env_for(lease.domain_id), echo=lambda line: None,
                          stop_timeout_s=HANG_GUARD_S, stall_timeout_s=HANG_GUARD_S).run(timeout_s=3 * HANG_GUARD_S)
        assert result.exit_code == 0, result.message
        yield path
    finally:
        lease.release()


def test_the_bag_holds_the_markers_once_in_the_tf_frames(recorded_bag):
    from insect_sim.recording.bag_io import open_bag
    from insect_sim.recording.decode import topic_decoder
    from insect_sim.recording.qos import profiles_from_yaml
    bag = open_bag(recorded_bag)
    info = bag.topics[TOPIC_MARKERS]
    assert info.type_name == "visualization_msgs/msg/MarkerArray" and info.message_count == 1
    assert [q.durability for q in profiles_from_yaml(info.qos_yaml)] == ["transient_local"]
    (message,) = list(bag.messages({TOPIC_MARKERS}))
    assert message.log_time_ns == 0
    frames = {m.header.frame_id for m in topic_decoder(bag, TOPIC_MARKERS)(message.data).markers}
    assert frames == {FRAME_BASE, *(wing_frame(s) for s in WING_SIDES)}
    # every body pose of the run is in the bag with both wings, so the markers move with them
    assert bag.topics[TOPIC_TF].message_count == STEPS // EVERY + 1
    assert bag.topics[TOPIC_TF_STATIC].message_count == 1
    assert bag.topics[TOPIC_STATE].message_count == STEPS + 1


@pytest.mark.skipif(_node_missing() is not None, reason=_node_missing() or "")
def test_foxglove_stack_decodes_every_message_and_the_tf_tree_is_complete(recorded_bag):
    from insect_sim.recording.bag_io import open_bag
    frames = ",".join(EXPECTED_PARENTS)
    done = subprocess.run(["node", str(CHECK / "check_bag.mjs"), str(recorded_bag), "--root", FRAME_ODOM,
                           "--frames", frames], capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr
    report = json.loads(done.stdout)
    counts = {t: i.message_count for t, i in open_bag(recorded_bag).topics.items()}
    assert {t: v["decoded"] for t, v in report["topics"].items()} == counts
    assert report["tf_parent_of"] == EXPECTED_PARENTS
    assert report["tf_roots"] == [FRAME_ODOM]
    assert report["markers"] == 1 + len(WING_SIDES)
    assert report["problems"] == []


@pytest.mark.skipif(_node_missing() is not None, reason=_node_missing() or "")
def test_foxglove_check_refuses_a_spoiled_message_and_a_broken_tree(recorded_bag, tmp_path):
    """The check can fail: one body state cut short, and the tf tree without /tf_static."""
    from insect_sim.recording.bag_io import BagWriter, open_bag
    source = open_bag(recorded_bag)

    def copy(path, keep, spoil):
        with BagWriter(path) as writer:
            for topic, info in sorted(source.topics.items()):
                if keep(topic):
                    writer.add_topic(topic, info.type_name, info.definition, info.qos_yaml)
            for k, m in enumerate(source.messages()):
                if keep(m.topic):
                    writer.write(m.topic, spoil(m, k), m.log_time_ns, m.publish_time_ns)
        return path

    tenth_state = [k for k, m in enumerate(source.messages()) if m.topic == TOPIC_STATE][10]
    cut = copy(tmp_path / "cut.mcap", lambda t: True,
               lambda m, k: m.data[:20] if k == tenth_state else m.data)
    no_static = copy(tmp_path / "no_static.mcap", lambda t: t != TOPIC_TF_STATIC, lambda m, k: m.data)
    results = {}
    for path in (cut, no_static):
        done = subprocess.run(["node", str(CHECK / "check_bag.mjs"), str(path), "--root", FRAME_ODOM,
                               "--frames", ",".join(EXPECTED_PARENTS)], capture_output=True, text=True,
                              timeout=HANG_GUARD_S)
        assert done.returncode == 1, done.stdout[-2000:] + done.stderr
        results[path.name] = json.loads(done.stdout)["problems"]
    assert any(p.startswith(f"{TOPIC_STATE}: message") and "does not decode" in p for p in results["cut.mcap"])
    # without the hinges the wings hang from two more roots
    assert any(p.startswith("the tf tree has 3 roots: ") for p in results["no_static.mcap"])


def test_render_gif_of_the_recorded_bag(recorded_bag, tmp_path):
    from PIL import Image

    from insect_sim.cli.main import main
    out = tmp_path / "hover.gif"
    assert main(["render", str(recorded_bag), "--out", str(out), "--start-wingbeat", "1",
                 "--wingbeats", "1", "--fps", "8"]) == 0
    image = Image.open(out)
    # one frame per body pose in wingbeats 1..2 (both ends included)
    assert image.n_frames == SPW // EVERY + 1
    colours = []
    for k in (0, image.n_frames // 2):
        image.seek(k)
        colours.append(np.asarray(image.convert("RGB")).reshape(-1, 3))
    # the body's brown and the wings' blue are drawn, and the wings move between the frames
    from insect_sim.graph.markers import BODY_COLOR
    brown = np.round(np.array(BODY_COLOR[:3]) * 255)
    assert np.any(np.all(np.abs(colours[0] - brown) <= 3, axis=1))
    bluish = [np.sum((c[:, 2] > c[:, 0] + 40) & (c[:, 2] > 200)) for c in colours]
    assert min(bluish) > 0 and bluish[0] != bluish[1]
    assert not list(tmp_path.glob(".*partial*"))
    # --force replaces the output
    assert main(["render", str(recorded_bag), "--out", str(out), "--force", "--wingbeats", "0.5"]) == 0
    assert Image.open(out).n_frames == SPW // (2 * EVERY) + 1


def test_render_window_outside_the_bag(recorded_bag, tmp_path, capsys):
    from insect_sim.cli.main import main
    out = tmp_path / "late.gif"
    assert main(["render", str(recorded_bag), "--out", str(out), "--start-wingbeat", "50"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"insect-hover render: error: {recorded_bag}: no body pose between wingbeats 50 and 52: "
                   f"the bag holds {WINGBEATS:g} wingbeats"]
    assert not out.exists()


@pytest.mark.skipif(shutil.which("ffmpeg") is not None, reason="ffmpeg is installed: .mp4 is written")
def test_render_mp4_without_ffmpeg_is_one_clear_line(recorded_bag, tmp_path, capsys):
    from insect_sim.cli.main import main
    out = tmp_path / "hover.mp4"
    assert main(["render", str(recorded_bag), "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"insect-hover render: error: --out {out}: .mp4 needs ffmpeg, which is not installed; write a .gif instead"]
    assert not out.exists()


def test_foxglove_layout_uses_the_bag_s_topics_and_fields(recorded_bag):
    from insect_sim.recording.bag_io import open_bag
    from insect_sim.recording.decode import topic_decoder
    from support.foxglove import layout as read_layout, plot_paths, resolve
    layout = read_layout()
    panels = layout["configById"]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
    bag = open_bag(recorded_bag)
    three_d = panels["3D!insect"]
    assert three_d["followTf"] == FRAME_BASE
    assert {k.removeprefix("frame:") for k in three_d["transforms"]} == {FRAME_ODOM, *EXPECTED_PARENTS}
    assert TOPIC_MARKERS in three_d["topics"] and set(three_d["topics"]) <= set(bag.topics)
    # the closed-loop panel's paths are checked on a run with the controller (test_estimator_closed_loop)
    closed = [p["value"] for p in panels["Plot!closed_loop"]["paths"]]
    assert {p.split(".")[0] for p in closed} == {qualified(TOPIC_CLOSED_LOOP)}
    paths = [p for p in plot_paths(panels) if p not in closed]
    assert {p.split(".")[0] for p in paths} >= {TOPIC_STATE}
    for field in ("u_nd", "w_nd", "q_nd", "theta_rad"):
        assert f"{TOPIC_STATE}.{field}" in paths
    last = {}
    for topic in {p.split(".", 1)[0] for p in paths}:
        assert bag.topics[topic].message_count > 0, topic
        decoder = topic_decoder(bag, topic)
        last[topic] = decoder([m for m in bag.messages({topic})][-1].data)
    for p in paths:
        topic, rest = p.split(".", 1)
        values = resolve(last[topic], "." + rest)
        assert len(values) == 1 and isinstance(values[0], float), (p, values)
