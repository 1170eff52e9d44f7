"""The tf frame tree of the wings (insect_sim.graph.frames) against the wing geometry of the loads
(insect_aero.wing_frames) and against directions known without either: the right wing points to
the insect's right at zero stroke, toward the tail at a stroke of +90 degrees."""
import math

import numpy as np
import pytest

from insect_aero.insects import load_insect
from insect_aero.kinematics import WingAngles
from insect_aero.wing_frames import wing_frames
from insect_sim.graph.frames import (PAPER_TO_ROS, WING_SIDES, quaternion_from_matrix, wing_root_pose,
                                     wing_rotation)


def _angles(stroke=0.0, pitch=0.0) -> WingAngles:
    values = dict.fromkeys(WingAngles.__dataclass_fields__, 0.0)
    values.update(stroke=stroke, pitch=pitch)
    return WingAngles(**{k: np.array([v]) for k, v in values.items()})


def _matrix_from_quaternion(x, y, z, w) -> np.ndarray:
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _wing_in_base(insect, side, angles) -> np.ndarray:
    """base_link <- wing rotation, composed from the two transforms as tf would (via quaternions)."""
    _, root = wing_root_pose(insect, side)
    r_root = _matrix_from_quaternion(*quaternion_from_matrix(root))
    r_wing = _matrix_from_quaternion(*quaternion_from_matrix(wing_rotation(angles, side)))
    return r_root @ r_wing


@pytest.mark.parametrize("insect_name", ["hoverfly", "hawkmoth"])
def test_wing_frames_are_the_loads_geometry(insect_name):
    insect = load_insect(insect_name)
    beta = insect.stroke_plane_angle_rad
    for stroke, pitch in [(0.0, 0.0), (1.1, 0.3), (-0.7, -1.2), (2.5, 2.9)]:
        angles = _angles(stroke, pitch)
        f = wing_frames(angles, beta)
        r = _wing_in_base(insect, "right", angles)
        np.testing.assert_allclose(r[:, 0], PAPER_TO_ROS @ f.e_span[0], atol=1e-12)
        np.testing.assert_allclose(r[:, 1], PAPER_TO_ROS @ f.e_chord[0], atol=1e-12)
        np.testing.assert_allclose(r[:, 2], PAPER_TO_ROS @ f.e_normal[0], atol=1e-12)
        left = _wing_in_base(insect, "left", angles)
        mirror = np.array([1.0, -1.0, 1.0])      # x-z plane, the same in both axis conventions
        np.testing.assert_allclose(left[:, 0], r[:, 0] * mirror, atol=1e-12)
        np.testing.assert_allclose(left[:, 1], r[:, 1] * mirror, atol=1e-12)
        assert np.linalg.det(left) == pytest.approx(1.0)


def test_directions_known_without_the_geometry():
    insect = load_insect("hoverfly")
    beta = insect.stroke_plane_angle_rad
    # zero stroke: the right wing points to the insect's right, ROS -y (REP 103: y left)
    np.testing.assert_allclose(_wing_in_base(insect, "right", _angles())[:, 0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(_wing_in_base(insect, "left", _angles())[:, 0], [0, 1, 0], atol=1e-12)
    # +90 degrees of stroke (toward the tail) in a stroke plane pitched nose-down by beta: the
    # span points backward and, for beta > 0, up (the plane's rear edge is higher)
    span = _wing_in_base(insect, "right", _angles(stroke=math.pi / 2))[:, 0]
    np.testing.assert_allclose(span, [-math.cos(beta), 0.0, math.sin(beta)], atol=1e-12)
    # the hinge is above the centre of mass (Ellington 1984b; insect_aero.planform)
    for side in WING_SIDES:
        hinge, _ = wing_root_pose(insect, side)
        assert hinge[2] > 0 and hinge[1] == 0.0


def test_quaternion_from_matrix_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        x, y, z, w = quaternion_from_matrix(_matrix_from_quaternion(*q))
        expected = q if q[3] >= 0 else -q
        np.testing.assert_allclose([x, y, z, w], expected, atol=1e-12)
    for angle in (0.0, math.pi):               # the w = 0 and identity corners
        r = np.array([[1, 0, 0], [0, math.cos(angle), -math.sin(angle)], [0, math.sin(angle), math.cos(angle)]])
        np.testing.assert_allclose(_matrix_from_quaternion(*quaternion_from_matrix(r)), r, atol=1e-12)


def test_flap_cache_is_the_direct_computation():
    """The dynamics node's per-phase cache gives the rotation of the step's own time t_k."""
    from insect_aero.kinematics import wing_angles
    from insect_sim.graph.frames import WingFlapCache
    from insect_sim.graph.sim_setup import build_setup
    system = build_setup("hoverfly", 16, "midpoint").system
    cache = WingFlapCache(system)
    for step in (0, 5, 16 + 5, 3 * 16 + 11):
        t_reduced = (step % 16) * system.dt_s
        angles = wing_angles(system.kinematics, t_reduced)
        for side in WING_SIDES:
            assert cache.quaternions(step)[side] == quaternion_from_matrix(wing_rotation(angles, side))
    assert cache.quaternions(5) is cache.quaternions(21)
