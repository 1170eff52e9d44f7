"""Stage (b) of the blade-element loads for one sample and one body state, compiled.

The same equations (B1)-(B9) as :func:`insect_aero.blade_element.right_wing_load_array`, in
loops over the strips: at one sample and one body state the numpy form spends most of its time
in the overhead of its ~50 small array calls (measured 26 us a call on a 2-core machine, against
the ~10^4 flops of the stage), and this is what a single trajectory (``simulate``, ``identify``)
and the aero node compute every step. Compiled with numba (pinned in requirements/pinned.txt),
its machine code cached beside this file (``cache=True``), so a process compiles it once per
installation and later processes load it. Without numba, :data:`one_sample_loads` is None and
the numpy form is used for every shape.

The strip sums are taken in strip order and the products in the order of the numpy form's
matrix products, which numpy leaves to BLAS: the two forms agree to round-off (tested), and
every one-sample caller gets this one (bit-identical among themselves: the in-process loop and
the aero node compute the same floats).
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:              # the numpy form is used instead
    numba = None


def _sign(x: float) -> float:
    """numpy.sign on a float: -1, 0 or 1 (NaN stays NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x


def _one_sample_loads(velocity, basis, motion, weights, half_rho_c_dr, quarter_chord, cp_slope_chord,
                      arm_mid_chord, cl, cd, air, has_air, out):
    """velocity (7, 4 S), basis (43, 21), motion (7,), strip constants (S, 5) and (S,); cl, cd:
    (offset, amplitude, frequency, phase rad) of the lift and drag fits; air (4, S): the strip
    air's u, w and their material rates (``blade_element.StripAir``), used if ``has_air``;
    out (21,)."""
    s_count = weights.shape[0]
    sums = np.zeros(35)                             # the strip sums of row r with weight w: r * 5 + w
    v = np.zeros(4)
    munk_u = 0.0                                    # sum a_u,i c_i^2 v_nm,i and the same for w
    munk_w = 0.0
    for i in range(s_count):
        # (B1, B7) the strip velocities: the body motion times the velocity coefficients
        for f in range(4):
            acc = 0.0
            for m in range(7):
                acc += motion[m] * velocity[m, f * s_count + i]
            if has_air:
                # relative to the air: a as a body velocity -a, its rate as a body acceleration
                # (the u, w, u_dot, w_dot rows), in the numpy form's order
                col = f * s_count + i
                acc -= (air[0, i] * velocity[1, col] + air[1, i] * velocity[2, col]
                        + air[2, i] * velocity[4, col] + air[3, i] * velocity[5, col])
            v[f] = acc
        if has_air:
            munk_u += air[0, i] * v[2] * weights[i, 2]
            munk_w += air[1, i] * v[2] * weights[i, 2]
        v_n, v_c = v[0], v[1]
        speed = math.hypot(v_c, v_n)
        # (B2) angle of attack in [0, 90 deg]; (B3, B4) lift and drag per unit |v|
        alpha = math.atan2(abs(v_n), abs(v_c))
        q_half = speed * half_rho_c_dr[i]
        c_l = cl[0] + cl[1] * math.sin(cl[2] * alpha + cl[3])
        c_d = cd[0] + cd[1] * math.cos(cd[2] * alpha + cd[3])
        lift = q_half * c_l * (_sign(v_n) * _sign(v_c))
        drag = q_half * c_d
        f_c = lift * v_n - drag * v_c
        minus_f_n = lift * v_c + drag * v_n
        # (B5) the centre of pressure's arm from the pitch axis
        arm = math.copysign(quarter_chord[i] - cp_slope_chord[i] * alpha, v_c) + arm_mid_chord[i]
        rows = (v_n, v_c, v[2], v[3], f_c, minus_f_n, arm * minus_f_n)
        for r in range(7):
            for w in range(5):
                sums[r * 5 + w] += rows[r] * weights[i, w]
    coef = np.zeros(43)
    for k in range(35):
        coef[k] = sums[k]
    q = motion[3]
    for j in range(3):
        coef[35 + j] = sums[1 * 5 + 2 + j] * q      # q sum c^2 v_c {1, r, x}
        coef[38 + j] = sums[2 * 5 + 2 + j] * q      # q sum c^2 v_nm {1, r, x}
    coef[41] = motion[1] * sums[2 * 5 + 2]          # u, w sum c^2 v_nm (the Munk term)
    coef[42] = motion[2] * sums[2 * 5 + 2]
    if has_air:                                     # with the velocity relative to the air
        coef[41] -= munk_u
        coef[42] -= munk_w
    for o in range(21):
        acc = 0.0
        for k in range(43):
            acc += coef[k] * basis[k, o]
        out[o] = acc


#: the compiled stage (b) of one sample, or None without numba
one_sample_loads = None
if numba is not None:
    _sign = numba.njit(cache=True)(_sign)
    one_sample_loads = numba.njit(cache=True)(_one_sample_loads)
