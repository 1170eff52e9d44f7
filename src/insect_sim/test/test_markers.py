"""The body and wing markers (insect_sim.graph.markers) and the side-view geometry of the render
(insect_sim.render.scene): the wing is the blade-element planform of the loads, placed by the tf
frames where the aerodynamics has it; the body spheroid has Table 1's length, the wingless body's
mass at the assumed density and the hover body angle; the projections are exact."""
import math

import numpy as np
import pytest

from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_aero.kinematics import WingAngles
from insect_aero.planform import DEFAULT_STRIPS, hinge_position_m, make_strips
from insect_aero.wing_frames import wing_frames
from insect_sim.graph.frames import (FRAME_BASE, PAPER_TO_ROS, WING_SIDES, quaternion_from_matrix, wing_frame,
                                     wing_root_pose, wing_rotation)
from insect_sim.graph.markers import (BODY_DENSITY_KG_M3, body_ellipsoid, marker_array, wing_triangles_m)
from insect_sim.render.scene import (FrameTree, Pose, SceneError, Shape, project, project_spheroid,
                                     rotation_from_quaternion, unique_triangles)


def _area(triangles: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.cross(triangles[:, 1] - triangles[:, 0],
                                                triangles[:, 2] - triangles[:, 0]), axis=1)) / 2)


@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_wing_triangles_are_the_strips_of_the_loads(name):
    insect = load_insect(name)
    tri = wing_triangles_m(insect)
    strips = make_strips(insect, DEFAULT_STRIPS)
    assert tri.shape == (4 * DEFAULT_STRIPS, 3, 3)
    front, back = tri[: len(tri) // 2], tri[len(tri) // 2:]
    # the planform area is the strips' (and S = R c of Table 1 to the midpoint rule's accuracy)
    assert _area(front) == pytest.approx(strips.area_m2, rel=1e-12)
    assert _area(front) == pytest.approx(insect.wing_area_m2, rel=2e-3)
    # flat, from the hinge to the tip, the pitch axis (y = 0) between trailing and leading edge
    assert np.all(tri[..., 2] == 0.0)
    assert tri[..., 0].min() == pytest.approx(0.0, abs=1e-15)
    assert tri[..., 0].max() == pytest.approx(insect.wing_length_m)
    a = insect.pitch_axis_from_leading_edge_nd
    assert tri[..., 1].max() == pytest.approx(a * strips.chord_m.max())
    assert tri[..., 1].min() == pytest.approx(-(1 - a) * strips.chord_m.max())
    # the second half lists the same triangles in the other winding (opposite normals)
    n_front = np.cross(front[:, 1] - front[:, 0], front[:, 2] - front[:, 0])
    n_back = np.cross(back[:, 1] - back[:, 0], back[:, 2] - back[:, 0])
    np.testing.assert_allclose(n_back, -n_front, atol=1e-18)
    assert np.all(n_front[:, 2] > 0)
    assert len(unique_triangles(tri)) == len(front)


@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_body_spheroid(name):
    insect = load_insect(name)
    body = body_ellipsoid(insect)
    assert body.length_m == insect.body_length_m
    volume = math.pi / 6 * body.length_m * body.diameter_m ** 2
    assert volume * BODY_DENSITY_KG_M3 == pytest.approx(insect.body_mass_kg, rel=1e-12)
    assert 0 < body.diameter_m < body.length_m
    assert np.linalg.det(body.rotation) == pytest.approx(1.0)
    chi = insect.body_angle_rad
    # the long axis nose-up by the body angle (REP 103: z up), the lateral axis unchanged
    np.testing.assert_allclose(body.rotation[:, 0], [math.cos(chi), 0.0, math.sin(chi)], atol=1e-15)
    np.testing.assert_allclose(body.rotation[:, 1], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(rotation_from_quaternion(*body.quaternion), body.rotation, atol=1e-12)


def test_marker_array_message():
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import Marker

    from insect_sim.graph.cdr import canonical_cdr
    from insect_sim.graph.convert import stamp_from_seconds
    insect = load_insect("hoverfly")
    msg = marker_array(insect, stamp_from_seconds(0.0))
    frames = {m.header.frame_id: m for m in msg.markers}
    assert set(frames) == {FRAME_BASE, *(wing_frame(s) for s in WING_SIDES)}
    assert len({(m.ns, m.id) for m in msg.markers}) == len(msg.markers)
    body = frames[FRAME_BASE]
    assert body.type == Marker.SPHERE and body.frame_locked
    assert (body.scale.x, body.scale.y) == (insect.body_length_m, body_ellipsoid(insect).diameter_m)
    for side in WING_SIDES:
        wing = frames[wing_frame(side)]
        assert wing.type == Marker.TRIANGLE_LIST and wing.frame_locked and wing.lifetime.sec == 0
        points = np.array([[p.x, p.y, p.z] for p in wing.points])
        np.testing.assert_array_equal(points, wing_triangles_m(insect).reshape(-1, 3))
    # the canonical bytes the node publishes hold the same message (the colours are float32)
    data = serialize_message(msg)
    assert deserialize_message(canonical_cdr(data, type(msg)), type(msg)) == deserialize_message(data, type(msg))


def _angles(stroke, pitch) -> WingAngles:
    values = dict.fromkeys(WingAngles.__dataclass_fields__, 0.0)
    values.update(stroke=stroke, pitch=pitch)
    return WingAngles(**{k: np.array([v]) for k, v in values.items()})


@pytest.mark.parametrize("name", ["hoverfly", "bumblebee"])
def test_wing_marker_placed_by_the_frames_is_the_wing_of_the_loads(name):
    """The wing's points through base_link <- root <- wing (quaternions, as tf does) are the
    points hinge + r e_span + y e_chord of insect_aero.wing_frames (paper axes, mapped to REP 103)."""
    insect = load_insect(name)
    tri = wing_triangles_m(insect)
    local = tri.reshape(-1, 3)
    for stroke, pitch in [(0.0, 0.5), (1.2, 2.4), (-0.9, 0.6)]:
        angles = _angles(stroke, pitch)
        f = wing_frames(angles, insect.stroke_plane_angle_rad)
        hinge, root = wing_root_pose(insect, "right")
        tree = FrameTree()
        tree.add(FRAME_BASE, "right_wing_root", 0, Pose(hinge, rotation_from_quaternion(*quaternion_from_matrix(root))))
        tree.add("right_wing_root", "right_wing", 0,
                 Pose(np.zeros(3), rotation_from_quaternion(*quaternion_from_matrix(wing_rotation(angles, "right")))))
        placed = tree.pose_at("right_wing", 0, FRAME_BASE).apply(local)
        paper = hinge_position_m(insect) + np.outer(local[:, 0], f.e_span[0]) + np.outer(local[:, 1], f.e_chord[0])
        np.testing.assert_allclose(placed, paper @ PAPER_TO_ROS.T, atol=1e-13)


def test_frame_tree_lookup_and_errors():
    tree = FrameTree()
    rot = rotation_from_quaternion(0.0, 0.0, math.sin(0.25), math.cos(0.25))
    tree.add("odom", "base", 100, Pose(np.array([1.0, 0, 0]), np.eye(3)))
    tree.add("odom", "base", 0, Pose(np.zeros(3), np.eye(3)))
    tree.add("base", "arm", 0, Pose(np.array([0, 2.0, 0]), rot))
    # the latest sample at or before the time (the first one before any)
    np.testing.assert_allclose(tree.pose_at("arm", 50, "odom").translation, [0, 2, 0])
    np.testing.assert_allclose(tree.pose_at("arm", 100, "odom").translation, [1, 2, 0])
    np.testing.assert_allclose(tree.pose_at("arm", 10**9, "odom").rotation, rot)
    with pytest.raises(SceneError, match="two parents"):
        tree.add("elsewhere", "arm", 5, Pose(np.zeros(3), np.eye(3)))
    with pytest.raises(SceneError, match="not connected to odom"):
        tree.pose_at("hand", 0, "odom")
    tree.add("hand", "odom", 0, Pose(np.zeros(3), np.eye(3)))
    tree.add("odom2", "hand", 0, Pose(np.zeros(3), np.eye(3)))
    tree.add("arm", "odom2", 0, Pose(np.zeros(3), np.eye(3)))
    with pytest.raises(SceneError, match="cycle"):
        tree.pose_at("arm", 0, "root")


def test_spheroid_outline_is_the_projection_of_its_surface():
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.normal(size=4)
        pose = Pose(rng.normal(size=3), rotation_from_quaternion(*q))
        axes = rng.uniform(0.5, 3.0, size=3)
        centre, width, height, angle = project_spheroid(pose, axes)
        # the support function of the projected surface points in every direction of the x-z plane
        u, v = np.meshgrid(np.linspace(0, np.pi, 400), np.linspace(0, 2 * np.pi, 800))
        unit = np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], axis=-1).reshape(-1, 3)
        surface = pose.apply(unit * axes / 2)[:, [0, 2]]
        a = math.radians(angle)
        major, minor = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        np.testing.assert_allclose(centre, pose.translation[[0, 2]])
        assert np.max((surface - centre) @ major) == pytest.approx(width / 2, rel=1e-4)
        assert np.max((surface - centre) @ minor) == pytest.approx(height / 2, rel=1e-4)
        assert width >= height


def test_projected_shapes_sorted_by_depth():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 0, 1]]], dtype=float)
    near = project(Shape("a", (1, 0, 0, 1), triangles=tri), Pose(np.array([0, -1.0, 0]), np.eye(3)), key=0)
    far = project(Shape("b", (0, 1, 0, 1), pose=Pose(np.zeros(3), np.eye(3)), axes_m=np.ones(3)),
                  Pose(np.array([0, 2.0, 0]), np.eye(3)), key=1)
    assert near.depth_m == -1.0 and far.depth_m == 2.0
    np.testing.assert_array_equal(near.polygons[0], [[0, 0], [1, 0], [0, 1]])
    assert far.ellipse[1] == pytest.approx(1.0) and far.ellipse[2] == pytest.approx(1.0)
