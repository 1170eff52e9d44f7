"""The insect's body and wings as visualization_msgs/MarkerArray, drawn in the tf frames that the
dynamics node moves (insect_sim.graph.frames), so a viewer (Foxglove's 3D panel, RViz) shows the
insect flapping and moving from /tf alone.

- Wings: the blade-element strips of the loads (:func:`insect_aero.planform.make_strips`, the
  beta-distribution chord of Ellington 1984b with the Table 1 r2/R and mean chord), each strip a
  rectangle of two triangles in the wing frame: x along the span from the hinge, y from trailing
  to leading edge with the pitch axis at ``pitch_axis_from_leading_edge_nd`` of the local chord
  behind the leading edge (x = span, y = chord, as in frames.py), z = 0 (flat plate). One
  TRIANGLE_LIST per wing in ``<side>_wing``; every triangle is listed with both windings, so a
  viewer that culls back faces shows the wing from both sides.
- Body: a prolate spheroid (a SPHERE marker scaled to its axes) in ``base_link``, of length l_b
  (Table 1: l_b/R times R, Sun, Wang & Xiong 2007) and of the diameter at which a spheroid of
  the wingless body's mass has the density of water, d = sqrt(6 m_bd / (pi rho l_b)) with
  rho = 1000 kg/m^3 (ASSUMPTION: Table 1 gives no body width; insect tissue is close to water).
  Centred on the centre of mass (ASSUMPTION), its long axis pitched nose-up by the hover body
  angle chi from the body x axis (the body axes are horizontal at equilibrium, docs/physics.md).

The geometry functions are pure (numpy); :func:`marker_array` builds the message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insect_aero.insects import InsectParams
from insect_aero.planform import DEFAULT_STRIPS, make_strips
from insect_sim.graph.frames import FRAME_BASE, WING_SIDES, quaternion_from_matrix, wing_frame

#: ASSUMPTION (module doc): the body's density, for its diameter
BODY_DENSITY_KG_M3 = 1000.0
MARKER_NAMESPACE = "insect"
BODY_MARKER_ID = 0
#: marker id of each wing (after the body's)
WING_MARKER_IDS = {side: 1 + i for i, side in enumerate(WING_SIDES)}
#: RGBA
BODY_COLOR = (0.55, 0.35, 0.15, 1.0)
WING_COLOR = (0.55, 0.75, 1.0, 0.6)


@dataclass(frozen=True)
class BodyEllipsoid:
    """The body drawn as a prolate spheroid in base_link (REP 103: x fwd, y left, z up)."""

    length_m: float
    diameter_m: float
    #: rotation of the spheroid's axes (x = long axis) in base_link
    rotation: np.ndarray

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        return quaternion_from_matrix(self.rotation)


def body_ellipsoid(insect: InsectParams) -> BodyEllipsoid:
    """The body of ``insect`` (module doc: l_b from Table 1; diameter and centre ASSUMPTION)."""
    length = insect.body_length_m
    diameter = math.sqrt(6.0 * insect.body_mass_kg / (math.pi * BODY_DENSITY_KG_M3 * length))
    chi = insect.body_angle_rad
    # nose up by chi: in REP 103 (z up) a rotation by -chi about y lifts +x toward +z
    c, s = math.cos(chi), math.sin(chi)
    rotation = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return BodyEllipsoid(length, diameter, rotation)


def wing_triangles_m(insect: InsectParams, n_strips: int = DEFAULT_STRIPS) -> np.ndarray:
    """(6 n_strips, 3, 3): the triangles of one wing in its wing frame, in metres; each strip's
    two triangles in one winding, then the same two in the other (module doc)."""
    strips = make_strips(insect, n_strips)
    half = strips.width_m / 2.0
    leading = strips.pitch_axis_offset_nd * strips.chord_m          # y of the leading edge
    trailing = leading - strips.chord_m                               # y of the trailing edge
    triangles = []
    for r, le, te in zip(strips.radius_m.tolist(), leading.tolist(), trailing.tolist()):
        a, b = (r - half, te, 0.0), (r + half, te, 0.0)
        c, d = (r + half, le, 0.0), (r - half, le, 0.0)
        triangles += [(a, b, c), (a, c, d)]
    front = np.array(triangles, dtype=float)
    return np.concatenate([front, front[:, ::-1, :]])


def _fill_header(marker, frame_id: str, stamp) -> None:
    marker.header.frame_id = frame_id
    marker.header.stamp = stamp
    marker.ns = MARKER_NAMESPACE
    marker.action = marker.ADD
    # follow the frame as it moves: drawn at the frame's current transform, not at stamp's
    marker.frame_locked = True
    marker.pose.orientation.w = 1.0


def _fill_color(color, rgba) -> None:
    color.r, color.g, color.b, color.a = (float(v) for v in rgba)


def marker_array(insect: InsectParams, stamp, n_strips: int = DEFAULT_STRIPS, frame_prefix: str = ""):
    """visualization_msgs/MarkerArray: the body (SPHERE scaled to the spheroid, in base_link) and
    both wings (TRIANGLE_LIST in <side>_wing), lifetime 0 (kept until replaced); the frame ids
    with the graph's ``frame_prefix`` (none in the default namespace)."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    body = Marker(id=BODY_MARKER_ID, type=Marker.SPHERE)
    _fill_header(body, frame_prefix + FRAME_BASE, stamp)
    shape = body_ellipsoid(insect)
    o = body.pose.orientation
    o.x, o.y, o.z, o.w = shape.quaternion
    body.scale.x, body.scale.y, body.scale.z = shape.length_m, shape.diameter_m, shape.diameter_m
    _fill_color(body.color, BODY_COLOR)
    markers = [body]
    points = [Point(x=float(x), y=float(y), z=float(z))
              for x, y, z in wing_triangles_m(insect, n_strips).reshape(-1, 3).tolist()]
    for side in WING_SIDES:
        wing = Marker(id=WING_MARKER_IDS[side], type=Marker.TRIANGLE_LIST)
        _fill_header(wing, frame_prefix + wing_frame(side), stamp)
        wing.scale.x = wing.scale.y = wing.scale.z = 1.0
        _fill_color(wing.color, WING_COLOR)
        wing.points = points
        markers.append(wing)
    return MarkerArray(markers=markers)
