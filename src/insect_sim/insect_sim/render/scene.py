"""The insect as a recorded bag shows it: the markers (visualization_msgs/MarkerArray) placed by
the frame tree (tf2_msgs/TFMessage on /tf and /tf_static) at each body pose, in the root frame of
the tree (``odom``), and projected on its x-z plane for a side view. Pure: numpy on the decoded
messages (:mod:`insect_sim.render.bag_scene` reads them from a bag), no ROS, no plotting.

A transform at time t is the latest sample of its edge with a stamp <= t (a static edge has one,
stamp 0), as tf2 looks up a frame; the frames of the animation are the stamps of the root ->
body samples (the dynamics node publishes the body and both wings in one message).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np

#: visualization_msgs/Marker types drawn (the others are not drawn)
SPHERE = 2
TRIANGLE_LIST = 11


class SceneError(ValueError):
    """The recorded data cannot be drawn (a frame missing from the tree, no marker, ...)."""


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """3x3 rotation matrix of a (normalised here) quaternion."""
    n = np.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0.0:
        raise SceneError("a zero quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@dataclass(frozen=True)
class Pose:
    """A rigid transform: p_parent = rotation @ p_child + translation."""
    translation: np.ndarray     # (3,)
    rotation: np.ndarray        # (3, 3)

    def compose(self, child: "Pose") -> "Pose":
        return Pose(self.rotation @ child.translation + self.translation, self.rotation @ child.rotation)

    def apply(self, points: np.ndarray) -> np.ndarray:
        return points @ self.rotation.T + self.translation


IDENTITY = Pose(np.zeros(3), np.eye(3))


@dataclass
class FrameTree:
    """Samples of every edge of the tf tree: child -> (parent, [stamps], [poses])."""
    edges: dict[str, tuple[str, list[int], list[Pose]]] = field(default_factory=dict)

    def add(self, parent: str, child: str, stamp_ns: int, pose: Pose) -> None:
        known = self.edges.get(child)
        if known is None:
            self.edges[child] = (parent, [stamp_ns], [pose])
            return
        if known[0] != parent:
            raise SceneError(f"frame {child} has two parents in the bag: {known[0]} and {parent}")
        stamps, poses = known[1], known[2]
        i = bisect.bisect_right(stamps, stamp_ns)
        stamps.insert(i, stamp_ns)
        poses.insert(i, pose)

    def parent(self, frame: str) -> str | None:
        edge = self.edges.get(frame)
        return None if edge is None else edge[0]

    def pose_at(self, frame: str, stamp_ns: int, root: str) -> Pose:
        """The pose of ``frame`` in ``root`` at ``stamp_ns``."""
        pose = IDENTITY
        at = frame
        seen = set()
        while at != root:
            if at in seen:
                raise SceneError(f"the tf tree has a cycle through {at}")
            seen.add(at)
            edge = self.edges.get(at)
            if edge is None:
                raise SceneError(f"frame {frame} is not connected to {root} in the bag's tf tree "
                                 f"(no transform to {at}'s parent)")
            parent, stamps, poses = edge
            i = bisect.bisect_right(stamps, stamp_ns) - 1
            pose = poses[max(i, 0)].compose(pose)
            at = parent
        return pose


@dataclass(frozen=True)
class Shape:
    """One marker, in its own frame: triangles (T, 3, 3) or a spheroid (pose and axes)."""
    frame_id: str
    rgba: tuple[float, float, float, float]
    triangles: np.ndarray | None = None
    pose: Pose = IDENTITY
    axes_m: np.ndarray | None = None     # full lengths along the shape's x, y, z (SPHERE scale)


def unique_triangles(triangles: np.ndarray) -> np.ndarray:
    """The triangles without their repeats in another winding (a marker may list both windings
    for viewers that cull back faces; drawn twice, a translucent wing would look darker)."""
    seen, keep = set(), []
    for i, tri in enumerate(triangles):
        key = tuple(sorted(map(tuple, np.round(tri, 12).tolist())))
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return triangles[keep]


@dataclass(frozen=True)
class ProjectedShape:
    """A shape in the side view (x, z of the root frame): polygons, or an ellipse, and its depth
    (mean y: larger is farther from a viewer on the -y side)."""
    key: int                                 # the shape's index in the list drawn
    rgba: tuple[float, float, float, float]
    depth_m: float
    polygons: np.ndarray | None = None       # (T, 3, 2)
    ellipse: tuple[np.ndarray, float, float, float] | None = None   # centre (2,), width, height, angle deg


def project_spheroid(pose: Pose, axes_m: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    """The outline of an ellipsoid (centre pose.translation, semi-axes axes_m/2 along the columns
    of pose.rotation) seen along y: the ellipse of the 2x2 block (x, z) of its shape matrix
    R diag(a^2) R^T (orthographic projection of an ellipsoid). (centre, width, height, angle)."""
    semi = np.asarray(axes_m, dtype=float) / 2.0
    shape = pose.rotation @ np.diag(semi ** 2) @ pose.rotation.T
    block = shape[np.ix_([0, 2], [0, 2])]
    values, vectors = np.linalg.eigh(block)
    major = vectors[:, 1]
    angle = float(np.degrees(np.arctan2(major[1], major[0])))
    return (pose.translation[[0, 2]], 2.0 * float(np.sqrt(values[1])), 2.0 * float(np.sqrt(values[0])), angle)


def project(shape: Shape, frame_pose: Pose, key: int = 0) -> ProjectedShape:
    """``shape`` placed by the pose of its frame, projected on the x-z plane."""
    if shape.triangles is not None:
        world = frame_pose.apply(shape.triangles.reshape(-1, 3)).reshape(shape.triangles.shape)
        return ProjectedShape(key, shape.rgba, float(world[..., 1].mean()), polygons=world[..., [0, 2]])
    pose = frame_pose.compose(shape.pose)
    return ProjectedShape(key, shape.rgba, float(pose.translation[1]),
                          ellipse=project_spheroid(pose, shape.axes_m))


@dataclass(frozen=True)
class SceneFrame:
    stamp_ns: int
    body_xz_m: np.ndarray                 # (2,) the body frame's origin in the side view
    shapes: tuple[ProjectedShape, ...]    # far to near


def scene_frames(tree: FrameTree, shapes: list[Shape], body_frame: str, root: str, stamps_ns) -> list[SceneFrame]:
    """The side view at each stamp, shapes sorted far to near."""
    frames = []
    for stamp in stamps_ns:
        projected = [project(s, tree.pose_at(s.frame_id, stamp, root), k) for k, s in enumerate(shapes)]
        projected.sort(key=lambda p: -p.depth_m)
        body = tree.pose_at(body_frame, stamp, root).translation
        frames.append(SceneFrame(int(stamp), body[[0, 2]], tuple(projected)))
    return frames


def extent_m(frames: list[SceneFrame]) -> tuple[float, float, float, float]:
    """(x_min, x_max, z_min, z_max) of everything drawn in any frame."""
    xs, zs = [], []
    for frame in frames:
        for s in frame.shapes:
            if s.polygons is not None:
                xs += [s.polygons[..., 0].min(), s.polygons[..., 0].max()]
                zs += [s.polygons[..., 1].min(), s.polygons[..., 1].max()]
            else:
                (cx, cz), w, h, _ = s.ellipse
                r = max(w, h) / 2.0
                xs += [cx - r, cx + r]
                zs += [cz - r, cz + r]
    if not xs:
        raise SceneError("nothing to draw")
    return min(xs), max(xs), min(zs), max(zs)
