"""The lock-step messages the nodes write as bytes (graph/cdr.FlatLayout) are the messages the
rclpy objects filled from the same library results serialize to: the aero node's AeroLoads and
WrenchStamped from a blade-element load array, the dynamics node's BodyState."""
import numpy as np
from rclpy.serialization import serialize_message

from insect_aero.blade_element import BodyMotion, right_wing_loads, wing_model
from insect_aero.insects import load_insect
from insect_aero.kinematics import wing_angles
from insect_aero.nondim import reference_scales
from insect_stability.trim import solve_trim
from insect_sim.graph.cdr import FlatLayout, canonical_cdr


def _fill_loads(out, loads):
    out.force_n.x, out.force_n.y, out.force_n.z = loads.force_n[0].tolist()
    out.moment_nm.x, out.moment_nm.y, out.moment_nm.z = loads.moment_nm[0].tolist()


def _fill_wing(out, b):
    for part in ("total", "translational", "rotational", "added_mass"):
        _fill_loads(getattr(out, part), getattr(b, part))


def test_aero_node_bytes_are_the_filled_messages():
    from geometry_msgs.msg import WrenchStamped
    from insect_msgs.msg import AeroLoads
    from insect_aero.blade_element import body_motion_components, right_wing_load_array, wing_geometry
    from insect_sim.nodes.aero_node import breakdown_values, pair_total, wrench_values
    insect = load_insect("hoverfly")
    kin = solve_trim(insect).require().kinematics
    model, scales = wing_model(insect), reference_scales(insect)
    for t_over_period in (0.0, 0.13, 0.37, 0.5, 0.81):
        angles = wing_angles(kin, t_over_period * kin.period_s)
        body = BodyMotion(np.array([0.03]), np.array([-0.02]), np.array([1.5]))
        array = right_wing_load_array(model, wing_geometry(model, angles), body_motion_components(body))
        right = right_wing_loads(model, angles, body)
        pair = right.both_wings()
        msg = AeroLoads(step_index=7)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 250
        msg.header.frame_id = "body"
        _fill_wing(msg.total, pair)
        _fill_wing(msg.right, right)
        _fill_wing(msg.left, right.mirrored())
        f, m = pair.total.force_n[0], pair.total.moment_nm[0]
        msg.force_x_nd = float(f[0]) / scales.force_n
        msg.force_z_nd = float(f[2]) / scales.force_n
        msg.moment_y_nd = float(m[1]) / scales.moment_nm
        encoded = FlatLayout(AeroLoads).encode([1, 250, "body", 7, *breakdown_values(array, scales)])
        assert encoded == canonical_cdr(serialize_message(msg), AeroLoads)
        # the wrench: the pair's total in REP 103 (y, z flipped), lateral parts exactly zero
        w = WrenchStamped()
        w.header.stamp.sec, w.header.stamp.nanosec = 1, 250
        w.header.frame_id = "base_link"
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = float(f[0]), -float(f[1]), -float(f[2])
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = float(m[0]), -float(m[1]), -float(m[2])
        encoded = FlatLayout(WrenchStamped).encode([1, 250, "base_link", *wrench_values(*pair_total(array))])
        assert encoded == canonical_cdr(serialize_message(w), WrenchStamped)
