"""The tf frame tree of the insect, in REP 103 axes (docs/interfaces.md, "Frames"):

    odom -> base_link                  body pose (/tf)
    base_link -> <side>_wing_root      wing hinge, fixed (/tf_static)
    <side>_wing_root -> <side>_wing    stroke, deviation and pitch rotations (/tf)

each frame id with the graph's ``frame_prefix`` in front (none in the default namespace, ``hf/`` for
a graph in /hf: /tf is global, so two graphs keep two trees), all published by the dynamics node, the body and both wings of a step in one TFMessage (two
publishers of /tf would interleave their messages of a step in an order that differs from run
to run, and so would a recording).

Wing frame axes (both sides): x from root to tip (the span), y from trailing to leading edge (the
chord), z = x × y (for the right wing the upper-surface normal, for the mirrored left wing the
lower-surface one). The vectors are those of :func:`insect_aero.wing_frames.wing_frames`, the one
wing geometry of the loads, so the frames show the wings the aerodynamics sees. The wing root has
the orientation of the wing at zero stroke, deviation and pitch in the stroke plane (which is
pitched by the stroke-plane angle beta), so the root -> wing rotation is the flapping alone.
"""

from __future__ import annotations

import math

import numpy as np

from insect_aero.kinematics import WingAngles
from insect_aero.planform import hinge_position_m
from insect_aero.wing_frames import wing_frames

FRAME_ODOM = "odom"
FRAME_BASE = "base_link"
WING_SIDES = ("right", "left")
#: paper body axes (x fwd, y right, z down) -> REP 103 base_link (x fwd, y left, z up)
PAPER_TO_ROS = np.diag([1.0, -1.0, -1.0])
#: the left wing is the mirror image of the right one in the body's x-z plane
_MIRROR_Y = np.array([1.0, -1.0, 1.0])
_ZERO_ANGLES = WingAngles(*(np.zeros(1) for _ in range(10)))


def wing_root_frame(side: str, prefix: str = "") -> str:
    return f"{prefix}{side}_wing_root"


def wing_frame(side: str, prefix: str = "") -> str:
    return f"{prefix}{side}_wing"


def check_frame_prefix(text: str) -> str:
    """A tf frame prefix (the graph's ``frame_prefix`` parameter, as robot_state_publisher's):
    empty, or names of letters, digits and "_" each followed by "/" (``hf/``); ValueError saying
    why not (tf2 refuses frame ids that start with "/")."""
    if text == "":
        return text
    if text.startswith("/") or not text.endswith("/"):
        raise ValueError(f"{text!r}: a frame prefix ends with '/' and does not start with one (e.g. 'hf/')")
    from insect_sim.graph.contract import is_name_token
    if not all(is_name_token(token) for token in text[:-1].split("/")):
        raise ValueError(f"{text!r}: only letters, digits, '_' and single '/' are allowed")
    return text


def _stroke_plane_to_body(beta_rad: float) -> np.ndarray:
    """Rotation of stroke-plane axes into paper body axes (insect_aero.wing_frames)."""
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    return np.array([[cb, 0.0, -sb], [0.0, 1.0, 0.0], [sb, 0.0, cb]])


def wing_axes(angles: WingAngles, side: str) -> np.ndarray:
    """3x3 matrix whose columns are the wing frame's x, y, z in stroke-plane axes (sample 0)."""
    f = wing_frames(angles, 0.0)
    span, chord = f.e_span[0], f.e_chord[0]
    if side == "left":
        span, chord = span * _MIRROR_Y, chord * _MIRROR_Y
    elif side != "right":
        raise ValueError(f"wing side {side!r} is not one of {WING_SIDES}")
    return np.column_stack([span, chord, np.cross(span, chord)])


def quaternion_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method: the largest of the four
    candidates is computed from the diagonal, the others from it, for accuracy)."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    candidates = (trace, r[0, 0], r[1, 1], r[2, 2])
    i = int(np.argmax(candidates))
    if i == 0:
        w = 0.5 * math.sqrt(1.0 + trace)
        x, y, z = (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)
    elif i == 1:
        x = 0.5 * math.sqrt(1.0 + 2 * r[0, 0] - trace)
        w, y, z = (r[2, 1] - r[1, 2]) / (4 * x), (r[0, 1] + r[1, 0]) / (4 * x), (r[0, 2] + r[2, 0]) / (4 * x)
    elif i == 2:
        y = 0.5 * math.sqrt(1.0 + 2 * r[1, 1] - trace)
        w, x, z = (r[0, 2] - r[2, 0]) / (4 * y), (r[0, 1] + r[1, 0]) / (4 * y), (r[1, 2] + r[2, 1]) / (4 * y)
    else:
        z = 0.5 * math.sqrt(1.0 + 2 * r[2, 2] - trace)
        w, x, y = (r[1, 0] - r[0, 1]) / (4 * z), (r[0, 2] + r[2, 0]) / (4 * z), (r[1, 2] + r[2, 1]) / (4 * z)
    sign = -1.0 if w < 0 else 1.0
    return (sign * float(x), sign * float(y), sign * float(z), sign * float(w))


def wing_root_pose(insect, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(translation (3,), rotation 3x3) of <side>_wing_root in base_link, REP 103."""
    rotation = PAPER_TO_ROS @ _stroke_plane_to_body(insect.stroke_plane_angle_rad) @ wing_axes(_ZERO_ANGLES, side)
    # both hinges on the plane of symmetry (insect_aero.planform.hinge_position_m)
    hinge = hinge_position_m(insect) * (_MIRROR_Y if side == "left" else 1.0)
    return PAPER_TO_ROS @ hinge, rotation


def wing_rotation(angles: WingAngles, side: str) -> np.ndarray:
    """Rotation of <side>_wing in <side>_wing_root (the flapping): W0^T W."""
    return wing_axes(_ZERO_ANGLES, side).T @ wing_axes(angles, side)


def fill_transform(tf, parent: str, child: str, translation, rotation: np.ndarray, stamp) -> None:
    """Write one geometry_msgs/TransformStamped."""
    tf.header.stamp = stamp
    tf.header.frame_id = parent
    tf.child_frame_id = child
    tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = (
        float(v) for v in translation)
    q = quaternion_from_matrix(rotation)
    tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z, tf.transform.rotation.w = q


class WingFlapCache:
    """Quaternions of root -> wing for both wings at step k's time t_k. The kinematics are
    sampled at the time reduced to the first wingbeat (insect_sim.dynamics.stepper.kinematics_time_s,
    as every sample of the graph), so a phase repeats the same floats: each phase is computed once
    and the step's transforms cost a lookup."""

    def __init__(self, system):
        self._system = system
        self._by_phase: dict[int, dict[str, tuple[float, float, float, float]]] = {}

    def quaternions(self, step: int) -> dict[str, tuple[float, float, float, float]]:
        from insect_aero.kinematics import wing_angles
        from insect_sim.dynamics.stepper import kinematics_time_s
        phase = int(step) % self._system.steps_per_wingbeat
        if phase not in self._by_phase:
            angles = wing_angles(self._system.kinematics, kinematics_time_s(self._system, phase, "step"))
            self._by_phase[phase] = {side: quaternion_from_matrix(wing_rotation(angles, side))
                                     for side in WING_SIDES}
        return self._by_phase[phase]


class ControlledWingFlap:
    """Quaternions of root -> wing for both wings at step k's time under the controls the
    kinematics node applied (``controls[j]`` of wingbeat j, :meth:`add`), from the same
    function (:func:`insect_aero.kinematics.controlled_wing_angles`, the previous, this and the
    next wingbeat's controls as wingbeats 0, 1, 2, the time reduced to wingbeat 1 as
    :func:`insect_sim.dynamics.closed_loop.wingbeat_sample_times`), at the step time.

    :meth:`quaternions` is None until the controls the step's angles depend on are in: those of
    this wingbeat and the one before, and from the blend window before the next reversal
    (phase >= 1 - f/2, f the flip fraction: the blend is centred on the reversal, §1 of
    docs/control.md) the next wingbeat's. Before that window the next control has no effect on
    the angles (they are exactly the wingbeat's own), so this wingbeat's stands in for it."""

    def __init__(self, system):
        self._system = system
        self._controls: dict = {}

    def add(self, wingbeat: int, control) -> None:
        self._controls[int(wingbeat)] = control
        for old in [k for k in self._controls if k < wingbeat - 3]:
            del self._controls[old]

    def quaternions(self, step: int) -> dict[str, tuple[float, float, float, float]] | None:
        from insect_aero.kinematics import ZERO_CONTROL, controlled_wing_angles
        from insect_sim.dynamics.stepper import kinematics_time_s
        n = self._system.steps_per_wingbeat
        wingbeat, phase = divmod(int(step), n)
        # conservative by 1e-9 at the window's edge: asking for the next control where it is
        # not used only waits for it, it does not change the angles
        needs_next = phase / n + 0.5 * self._system.kinematics.flip_fraction >= 1.0 - 1e-9
        needed = [k for k in (wingbeat - 1, wingbeat, wingbeat + 1 if needs_next else wingbeat) if k >= 0]
        if any(k not in self._controls for k in needed):
            return None
        own = self._controls[wingbeat]
        window = (self._controls[wingbeat - 1] if wingbeat > 0 else ZERO_CONTROL, own,
                  self._controls[wingbeat + 1] if needs_next else own)
        t = self._system.kinematics.period_s + kinematics_time_s(self._system, phase, "step")
        angles = controlled_wing_angles(self._system.kinematics, window, np.array([t]))
        return {side: quaternion_from_matrix(wing_rotation(angles, side)) for side in WING_SIDES}
