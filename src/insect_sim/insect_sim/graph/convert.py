"""Conversions between the libraries' values and the graph's messages, in one place.

Two frames meet here (docs/interfaces.md): the paper's body axes (x forward, y right, z down;
nose-up pitch positive), in which every library works and the insect_msgs topics are written,
and ROS REP 103 (odom and base_link: x forward, y left, z up) for the standard topics. Paper
axes map to REP 103 by diag(1, -1, -1), exact sign flips, so a value that goes out and comes
back is the same float; a nose-up pitch theta is a rotation of -theta about the ROS y axis.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time

from insect_aero.kinematics import WingAngles
from insect_sim.graph.contract import WING_STATE_FIELDS

_ANGLE_FIELDS = tuple(field for field, _attr in WING_STATE_FIELDS)   # in WingAngles order


def stamp_from_seconds(t_s: float) -> Time:
    """Simulated time in seconds -> builtin_interfaces/Time (rounded to the nanosecond)."""
    ns = int(round(t_s * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def wing_angle_key(wing) -> tuple[float, ...]:
    """The angles of a WingState message as a tuple, in WingAngles order."""
    return tuple(getattr(wing, f) for f in _ANGLE_FIELDS)


def angles_from_msg(wing) -> WingAngles:
    """WingState message -> length-1 WingAngles (exactly the floats that were published)."""
    return WingAngles(*(np.array([getattr(wing, f)]) for f in _ANGLE_FIELDS))


def fill_wing_state(out, angles: WingAngles, i: int = 0):
    """Write sample ``i`` of ``angles`` into an existing WingState message."""
    for field, attr in WING_STATE_FIELDS:
        setattr(out, field, float(getattr(angles, attr)[i]))
    return out


def fill_wrench_ros(wrench, force_n, moment_nm) -> None:
    """Paper-axes force and moment (3-vectors) -> an existing geometry_msgs/Wrench in REP 103
    base_link (y and z flip sign)."""
    wrench.force.x, wrench.force.y, wrench.force.z = float(force_n[0]), -float(force_n[1]), -float(force_n[2])
    wrench.torque.x, wrench.torque.y, wrench.torque.z = (float(moment_nm[0]), -float(moment_nm[1]),
                                                         -float(moment_nm[2]))


def longitudinal_loads_from_wrench(wrench) -> tuple[float, float, float]:
    """REP 103 base_link Wrench -> the paper's longitudinal loads (X_n, Z_n, M_nm)."""
    f, m = wrench.force, wrench.torque
    return f.x, -f.z, -m.y


def fill_odometry(odom, y) -> None:
    """Body state ``y`` = (u, w, q, theta, x, z) in paper axes -> the pose and twist of an
    existing nav_msgs/Odometry, odom -> base_link in REP 103."""
    odom.pose.pose.position.x = float(y[4])
    odom.pose.pose.position.z = -float(y[5])
    odom.pose.pose.orientation.y = math.sin(-0.5 * float(y[3]))
    odom.pose.pose.orientation.w = math.cos(-0.5 * float(y[3]))
    odom.twist.twist.linear.x = float(y[0])
    odom.twist.twist.linear.z = -float(y[1])
    odom.twist.twist.angular.y = -float(y[2])
