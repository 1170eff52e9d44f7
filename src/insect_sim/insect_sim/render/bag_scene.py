"""Reading what the side view needs from a recorded bag (no rclpy: the bag's own schemas):

- the markers: every visualization_msgs/MarkerArray topic (the visualizer node's body and wings);
  TRIANGLE_LIST and SPHERE markers are drawn, the latest message of a marker (ns, id) wins;
- the frame tree: every tf2_msgs/TFMessage topic (/tf and /tf_static);
- the body state (insect_msgs/BodyState): the readout (u, w, q, theta) and the wingbeat period.

Every missing piece is a :class:`BagError` naming the bag and what it lacks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_sim.graph.frames import FRAME_BASE, FRAME_ODOM
from insect_sim.recording.bag_io import BagError, BagReader, open_bag
from insect_sim.recording.decode import decode, topic_decoder, topics_of_type
from insect_sim.render.scene import (SPHERE, TRIANGLE_LIST, FrameTree, Pose, SceneError, Shape,
                                     rotation_from_quaternion, unique_triangles)

STATE_TYPE = "insect_msgs/msg/BodyState"
TF_TYPE = "tf2_msgs/msg/TFMessage"
MARKERS_TYPE = "visualization_msgs/msg/MarkerArray"


@dataclass(frozen=True)
class StateSample:
    u_m_s: float
    w_m_s: float
    q_rad_s: float
    theta_rad: float
    wingbeats: float       # wingbeat index + phase


@dataclass(frozen=True)
class BagScene:
    path: str
    tree: FrameTree
    shapes: list[Shape]
    root: str
    body_frame: str
    body_stamps_ns: list[int]           # the stamps of the root -> body transforms
    states: dict[int, StateSample]      # by stamp
    wingbeat_period_ns: float
    wingbeats: float                    # the last state's wingbeat position


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _pose(translation, rotation) -> Pose:
    return Pose(np.array([translation.x, translation.y, translation.z], dtype=float),
                rotation_from_quaternion(rotation.x, rotation.y, rotation.z, rotation.w))


def _shape(marker) -> Shape | None:
    rgba = (float(marker.color.r), float(marker.color.g), float(marker.color.b), float(marker.color.a))
    pose = _pose(marker.pose.position, marker.pose.orientation)
    if marker.type == TRIANGLE_LIST:
        points = np.array([[p.x, p.y, p.z] for p in marker.points], dtype=float)
        if len(points) < 3 or len(points) % 3:
            return None
        scale = np.array([marker.scale.x, marker.scale.y, marker.scale.z], dtype=float)
        triangles = pose.apply(points * scale).reshape(-1, 3, 3)
        return Shape(marker.header.frame_id, rgba, triangles=unique_triangles(triangles))
    if marker.type == SPHERE:
        return Shape(marker.header.frame_id, rgba, pose=pose,
                     axes_m=np.array([marker.scale.x, marker.scale.y, marker.scale.z], dtype=float))
    return None


def state_topic_of(bag: BagReader, state_topic: str | None) -> str:
    """The body-state topic: the one given (it must exist), else the bag's only BodyState topic
    of every step (a graph's ``stroboscopic_state`` holds the same states at phase 0 only)."""
    from insect_sim.graph.contract import TOPIC_STROBE
    if state_topic is not None:
        bag.check_topics([state_topic])
        return state_topic
    found = [t for t in topics_of_type(bag, STATE_TYPE) if t.rsplit("/", 1)[-1] != TOPIC_STROBE]
    if not found:
        listing = "; ".join(f"{t} ({i.type_name})" for t, i in sorted(bag.topics.items()))
        raise BagError(f"{bag.path}: no {STATE_TYPE} topic in the bag; its topics are: {listing or '(none)'}")
    if len(found) > 1:
        raise BagError(f"{bag.path}: {len(found)} {STATE_TYPE} topics ({', '.join(found)}): "
                       "choose one with --state-topic")
    return found[0]


def read_scene(path, state_topic: str | None = None) -> BagScene:
    """Open and validate the bag, decode markers, frame tree and body states."""
    bag = open_bag(path)
    state = state_topic_of(bag, state_topic)
    tf_topics = topics_of_type(bag, TF_TYPE)
    marker_topics = topics_of_type(bag, MARKERS_TYPE)
    for what, topics in (("tf2_msgs/msg/TFMessage (the frame tree, /tf)", tf_topics),
                         (f"{MARKERS_TYPE} (the body and wing markers of the visualizer node)", marker_topics)):
        if not topics:
            raise BagError(f"{bag.path}: no {what} topic in the bag: it cannot be drawn "
                           "(record with `insect-hover launch --record`)")
    roles = {state: STATE_TYPE, **{t: TF_TYPE for t in tf_topics}, **{t: MARKERS_TYPE for t in marker_topics}}
    decoders = {t: topic_decoder(bag, t, type_name) for t, type_name in roles.items()}
    tree = FrameTree()
    markers: dict[tuple[str, int], object] = {}
    states: dict[int, StateSample] = {}
    body_stamps: set[int] = set()
    try:
        for order, message in enumerate(bag.messages()):
            type_name = roles.get(message.topic)
            if type_name is None:
                continue
            msg = decode(bag, decoders[message.topic], message.data, order, message.topic, type_name)
            if type_name == TF_TYPE:
                for t in msg.transforms:
                    stamp = _stamp_ns(t.header.stamp)
                    tree.add(t.header.frame_id, t.child_frame_id, stamp,
                             _pose(t.transform.translation, t.transform.rotation))
                    if t.header.frame_id == FRAME_ODOM and t.child_frame_id == FRAME_BASE:
                        body_stamps.add(stamp)
            elif type_name == MARKERS_TYPE:
                for m in msg.markers:
                    markers[(m.ns, m.id)] = m
            else:
                states[_stamp_ns(msg.header.stamp)] = StateSample(
                    float(msg.u_m_s), float(msg.w_m_s), float(msg.q_rad_s), float(msg.theta_rad),
                    float(msg.wingbeat_index) + float(msg.phase))
    except SceneError as error:
        raise BagError(f"{bag.path}: {error}") from None
    except AttributeError as error:       # a schema without a field read here
        raise BagError(f"{bag.path}: a message lacks the field {error.name!r} that is drawn") from None
    shapes = [s for s in (_shape(m) for _, m in sorted(markers.items(), key=lambda kv: kv[0])) if s is not None]
    if not shapes:
        raise BagError(f"{bag.path}: no TRIANGLE_LIST or SPHERE marker on {', '.join(marker_topics)}")
    if not body_stamps:
        raise BagError(f"{bag.path}: no {FRAME_ODOM} -> {FRAME_BASE} transform on {', '.join(tf_topics)}")
    if len(states) < 2:
        raise BagError(f"{bag.path}: {len(states)} message(s) on {state}: at least 2 are needed")
    for s in shapes:
        try:
            tree.pose_at(s.frame_id, min(body_stamps), FRAME_ODOM)
        except SceneError as error:
            raise BagError(f"{bag.path}: {error}") from None
    first, last = min(states), max(states)
    span = states[last].wingbeats - states[first].wingbeats
    if not span > 0:
        raise BagError(f"{bag.path}: the body states on {state} do not advance in wingbeats")
    return BagScene(str(bag.path), tree, shapes, FRAME_ODOM, FRAME_BASE, sorted(body_stamps), states,
                    (last - first) / span, states[last].wingbeats)


def window_stamps(scene: BagScene, start_wingbeat: float, wingbeats: float) -> list[int]:
    """The body-pose stamps in [start, start + wingbeats] wingbeats; BagError if there is none."""
    t0 = start_wingbeat * scene.wingbeat_period_ns
    t1 = (start_wingbeat + wingbeats) * scene.wingbeat_period_ns
    # stamps are whole nanoseconds and the period is estimated from them: a pose at a window's
    # end is in it up to a millionth of a wingbeat (far less than a step)
    slack = 1e-6 * scene.wingbeat_period_ns
    stamps = [s for s in scene.body_stamps_ns if t0 - slack <= s <= t1 + slack]
    if not stamps:
        raise BagError(f"{scene.path}: no body pose between wingbeats {start_wingbeat:g} and "
                       f"{start_wingbeat + wingbeats:g}: the bag holds {scene.wingbeats:g} wingbeats")
    return stamps
