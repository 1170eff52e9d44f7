"""Induced velocity (inflow) of the hovering wing pair: actuator-disk momentum theory.

Models (:class:`InflowModel`):

``none``     air at rest (the plain quasi-steady model; exactly the loads of ``cycle_means``).
``uniform``  one induced velocity v through the stroke plane, uniform over the disk the two wings
             sweep (Rankine-Froude actuator disk; for hovering insects Ellington 1984, "The
             aerodynamics of hovering insect flight. V. A vortex theory", Phil Trans R Soc Lond B
             305:115-144, and VI, 305:145-181):

    disk      area A = Phi R^2 (two sectors of angle Phi and radius R, wing root at the hinge),
              in the stroke plane; unit normal n_up = (sin beta, 0, -cos beta) in body axes
              (x forward, z down; the stroke plane is the body x-y plane pitched nose-down by
              beta, see wing_frames.py);
    thrust    T = F . n_up, the cycle-mean aerodynamic force of the wing pair normal to the disk.
              The in-plane component (an H-force in rotor terms) does not drive the inflow, as in
              rotor momentum theory (Johnson 1980, Helicopter Theory, §2.3, §4.1);
    momentum  T = 2 rho A_e v sqrt(V_t^2 + (V_c + v)^2),  A_e = A / k^2          (1)
              with V_c = V_d . n_up (the disk's climb velocity) and V_t the in-plane speed of the
              disk centroid relative to the far air, V_d = V + omega_b x r_c (Glauert's 1926
              formula for a disk in oblique flow; in hover T = 2 rho A_e v^2);
    k         Ellington's induced-power factor (1984 V/VI: P_ind = k T w_0, w_0 the
              Rankine-Froude velocity sqrt(T / (2 rho A)); his vortex theory gives k ~ 1.1-1.2).
              Convention: k shrinks the effective disk to A / k^2, so that in hover
              v = k sqrt(T / (2 rho A)) and T v = k T w_0 is Ellington's induced power; the same
              single momentum balance (1) then holds at every perturbed state;
    wing      the air at the disk moves at a = -v n_up (downwash); the wing strips see the body
              velocity V - a = V + v n_up (a uniform shift of the body-velocity input of the
              blade-element model, so blade_element.py needs no change).

At every body state (u, w, q) v is re-solved (1) with T from the blade-element cycle mean at the
shifted velocity, so the derivative series include the inflow's response. At a hovering trim
(u = w = q = 0, mean force (0, 0, -W)) T = W cos beta, so v_trim = k sqrt(W cos beta / (2 rho A)).

Inclined stroke plane (the bumblebee, beta = 6 deg): the disk stays in the stroke plane (area
Phi R^2, not projected) and v is normal to it, balanced with the normal force W cos beta (the
rotor convention above). The alternative (v along the mean force, area projected on the
horizontal, Phi R^2 cos beta) changes v_trim by the factor 1/cos beta = 1.0055 and its vertical
component by cos^(-1/2) beta; both are below the other uncertainties of the model.

``local``    blade-element momentum theory per annulus x stroke-sector cell, each cell with its
             own induced velocity and climb velocity (including q x): ``insect_aero.local_inflow``.
             Same disk, normal and k as ``uniform``; ``n_sectors`` stroke sectors (default 16).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from insect_aero import local_inflow
from insect_aero.blade_element import BodyMotion, WingModel
from insect_aero.cycle_means import (DEFAULT_PHASES, CycleGeometry, MeanBreakdown, cycle_geometry, mean_breakdown,
                                     sample_times)
from insect_aero.insects import InsectParams
from insect_aero.kinematics import WingKinematicsParams
from insect_aero.nondim import ReferenceScales
from insect_aero.planform import hinge_position_m

INFLOW_MODELS = ("none", "uniform", "local")
#: Ellington (1984 V/VI) induced-power factor: 1 is the ideal Rankine-Froude disk.
DEFAULT_INDUCED_POWER_FACTOR = 1.0
#: the momentum solve stops when |T - momentum| < this fraction of T (or the step is below
#: SOLVER_STEP_TOLERANCE of v)
SOLVER_RESIDUAL_TOLERANCE = 1e-11
SOLVER_STEP_TOLERANCE = 1e-13
SOLVER_MAX_ITERATIONS = 60
#: allowed stroke-sector counts of the local cells. The cell thrust (L2) is a sum over the
#: cycle-mean phases (cycle_means.DEFAULT_PHASES = 120) weighted by each node's hat weight, so a
#: node needs phases inside its support (two sectors wide). Measured (hoverfly; phases on the
#: least-covered node, and the largest change of Z_w, M_q, X_u, M_u from 120 to 240 phases):
#: 32 sectors 4 phases, 0.2 %; 48 sectors 2 phases, 0.2 %; 64 sectors 2 phases, 1.2 %; 128
#: sectors 0 phases, Z_w -0.67 against -0.82 (docs/physics.md). 32 keeps four phases on every
#: node (48 keeps two, one phase from an empty node): above it, refused.
MIN_SECTORS, MAX_SECTORS = 2, 32


class InflowError(RuntimeError):
    """The momentum balance of the inflow model has no solution (or none was found)."""


@dataclass(frozen=True)
class InflowModel:
    """Which induced-velocity model, and its constant (Ellington's k for ``uniform``)."""

    name: str = "none"
    induced_power_factor: float = DEFAULT_INDUCED_POWER_FACTOR
    #: stroke-angle sectors of the ``local`` cells (ignored by the other models)
    n_sectors: int = local_inflow.DEFAULT_SECTORS

    def __post_init__(self) -> None:
        if self.name not in INFLOW_MODELS:
            raise ValueError(f"unknown inflow model {self.name!r}: choose one of {', '.join(INFLOW_MODELS)}")
        k = self.induced_power_factor
        if not (math.isfinite(k) and 0.5 <= k <= 3.0):
            raise ValueError(f"induced_power_factor must be in [0.5, 3] (Ellington's k ~ 1.1-1.2), got {k!r}")
        if not (isinstance(self.n_sectors, int) and MIN_SECTORS <= self.n_sectors <= MAX_SECTORS):
            raise ValueError(f"n_sectors must be an integer in [{MIN_SECTORS}, {MAX_SECTORS}] (more sectors than "
                             f"the {DEFAULT_PHASES} cycle phases resolve are refused), got {self.n_sectors!r}")

    @property
    def active(self) -> bool:
        return self.name != "none"

    @property
    def label(self) -> str:
        """``none``, ``uniform``, ``uniform:K``, ``local``, ``local:K`` or ``local:K:N`` (the form
        :func:`inflow_from_spec` reads)."""
        k_default = self.induced_power_factor == DEFAULT_INDUCED_POWER_FACTOR
        if self.name == "local" and self.n_sectors != local_inflow.DEFAULT_SECTORS:
            return f"local:{self.induced_power_factor:g}:{self.n_sectors}"
        if self.name == "none" or k_default:
            return self.name
        return f"{self.name}:{self.induced_power_factor:g}"


NO_INFLOW = InflowModel("none")


def inflow_from_spec(spec: str) -> InflowModel:
    """``none``, ``uniform[:K]`` or ``local[:K[:N]]`` (K = Ellington's induced-power factor k,
    N = stroke sectors of the local cells). Raises ValueError naming the spec and the reason."""
    name, _, rest = spec.strip().partition(":")
    factor, _, sectors = rest.partition(":")
    if name == "none" and rest:
        raise ValueError(f"inflow {spec!r}: the model 'none' takes no factor")
    if name not in INFLOW_MODELS:
        raise ValueError(f"inflow {spec!r}: unknown model {name!r} (choose none, uniform[:K] or local[:K[:N]])")
    if sectors and name != "local":
        raise ValueError(f"inflow {spec!r}: only 'local' takes a sector count")
    if rest and not factor:
        raise ValueError(f"inflow {spec!r}: empty induced-power factor")
    try:
        k = float(factor) if factor else DEFAULT_INDUCED_POWER_FACTOR
    except ValueError:
        raise ValueError(f"inflow {spec!r}: the induced-power factor {factor!r} is not a number") from None
    try:
        n = int(sectors) if sectors else local_inflow.DEFAULT_SECTORS
    except ValueError:
        raise ValueError(f"inflow {spec!r}: the sector count {sectors!r} is not an integer") from None
    try:
        return InflowModel(name, k, n)
    except ValueError as error:
        raise ValueError(f"inflow {spec!r}: {error}") from None


@dataclass(frozen=True)
class ActuatorDisk:
    """The disk swept by the two wings, body axes (x forward, z down), about the body CM."""

    area_m2: float                      # A = Phi R^2
    normal_up: tuple[float, float]      # (x, z) of n_up
    centroid_m: tuple[float, float]     # (x, z) of the swept area's centroid
    air_density_kg_m3: float
    induced_power_factor: float         # k

    @property
    def effective_area_m2(self) -> float:
        """A_e = A / k^2 of Eq. (1)."""
        return self.area_m2 / self.induced_power_factor ** 2


def actuator_disk(insect: InsectParams, kin: WingKinematicsParams,
                  induced_power_factor: float = DEFAULT_INDUCED_POWER_FACTOR) -> ActuatorDisk:
    """The swept disk of the wing pair for the kinematics ``kin`` (the centroid moves with phi_bar).

    Each wing sweeps a circular sector of half-angle Phi/2 and radius R with its apex at the
    hinge, its bisector along the span at the mean stroke angle; a sector's centroid lies
    2 R sin(Phi/2) / (3 Phi/2) from the apex. The left wing is the mirror image (same x, z)."""
    beta = kin.stroke_plane_angle_rad
    half = 0.5 * kin.stroke_amplitude_rad
    radius = insect.wing_length_m
    arm = 2.0 * radius * math.sin(half) / (3.0 * half)
    # bisector e_span(phi_bar) = (-sin phi_bar, cos phi_bar, 0) in stroke-plane axes, to body axes
    s = -math.sin(kin.mean_stroke_rad)
    hinge = hinge_position_m(insect)
    centroid = (float(hinge[0]) + arm * s * math.cos(beta), float(hinge[2]) + arm * s * math.sin(beta))
    return ActuatorDisk(area_m2=kin.stroke_amplitude_rad * radius ** 2,
                        normal_up=(math.sin(beta), -math.cos(beta)), centroid_m=centroid,
                        air_density_kg_m3=insect.air_density_kg_m3,
                        induced_power_factor=induced_power_factor)


def disk_velocity_m_s(disk: ActuatorDisk, u_m_s: float, w_m_s: float, q_rad_s: float) -> tuple[float, float]:
    """(V_c, V_t): climb velocity along n_up and in-plane speed of the disk centroid relative to
    the far air, for the body moving at (u, w) with pitch rate q (V_d = V + q e_y x r_c)."""
    xc, zc = disk.centroid_m
    vx = u_m_s + q_rad_s * zc
    vz = w_m_s - q_rad_s * xc
    nx, nz = disk.normal_up
    climb = vx * nx + vz * nz
    return climb, math.hypot(vx - climb * nx, vz - climb * nz)


def momentum_thrust_n(disk: ActuatorDisk, induced_m_s: float, climb_m_s: float, edgewise_m_s: float) -> float:
    """Right-hand side of Eq. (1): the thrust the disk's momentum flux carries at induced velocity v."""
    return (2.0 * disk.air_density_kg_m3 * disk.effective_area_m2 * induced_m_s
            * math.hypot(edgewise_m_s, climb_m_s + induced_m_s))


def hover_induced_velocity_m_s(disk: ActuatorDisk, thrust_n: float) -> float:
    """Eq. (1) at rest: v = sqrt(T / (2 rho A_e)) = k sqrt(T / (2 rho A))."""
    if thrust_n <= 0.0:
        raise InflowError(f"no downwash for a non-positive disk thrust ({thrust_n:.3g} N)")
    return math.sqrt(thrust_n / (2.0 * disk.air_density_kg_m3 * disk.effective_area_m2))


def trim_induced_velocity_m_s(insect: InsectParams, disk: ActuatorDisk) -> float:
    """v at a hovering trim: the trim makes the mean force (0, 0, -W), so T = W cos beta."""
    weight = insect.mass_kg * insect.gravity_m_s2
    return hover_induced_velocity_m_s(disk, weight * -disk.normal_up[1])


def effective_body_velocity_m_s(disk: ActuatorDisk, induced_m_s: float, u_m_s: float,
                                w_m_s: float) -> tuple[float, float]:
    """(u, w) the wing strips see: V + v n_up (the air at the disk moves at -v n_up)."""
    nx, nz = disk.normal_up
    return u_m_s + induced_m_s * nx, w_m_s + induced_m_s * nz


@dataclass(frozen=True)
class InflowSolution:
    """The solved momentum balance at one body state."""

    induced_velocity_m_s: float
    thrust_n: float            # blade-element T at the solution
    residual_n: float          # T - momentum thrust (Eq. 1)
    iterations: int            # thrust evaluations after the first one
    climb_m_s: float
    edgewise_m_s: float
    #: ``local``: the cell field v_ij (S, J) in m/s (induced_velocity_m_s is its disk mean)
    field_m_s: np.ndarray | None = None


def solve_induced_velocity(disk: ActuatorDisk, thrust_at: Callable[[float], float], climb_m_s: float,
                           edgewise_m_s: float, start_m_s: float) -> InflowSolution:
    """Solve Eq. (1), g(v) = T(v) - momentum(v) = 0, by the secant method from ``start_m_s``.

    ``thrust_at(v)`` is the blade-element thrust (N) with the induced velocity v. g decreases
    with v (a larger downwash lowers the angle of attack and raises the momentum flux), so the
    root is unique on v > 0; a secant step that leaves v > 0 is halved back. Raises
    :class:`InflowError` if no root is found."""
    def g(v: float) -> tuple[float, float]:
        t = float(thrust_at(v))
        return t - momentum_thrust_n(disk, v, climb_m_s, edgewise_m_s), t

    v0 = start_m_s
    g0, t0 = g(v0)
    v1 = v0 * (1.0 + 1e-3) if v0 > 0.0 else 1e-3
    iterations = 0
    for _ in range(SOLVER_MAX_ITERATIONS):
        g1, t1 = g(v1)
        iterations += 1
        if abs(g1) <= SOLVER_RESIDUAL_TOLERANCE * max(abs(t1), 1e-300):
            return InflowSolution(v1, t1, g1, iterations, climb_m_s, edgewise_m_s)
        if g1 == g0:
            break
        step = -g1 * (v1 - v0) / (g1 - g0)
        v_next = float(v1 + step)
        while v_next <= 0.0:
            step *= 0.5
            v_next = v1 + step
        v0, g0 = v1, g1
        v1 = v_next
        if abs(step) <= SOLVER_STEP_TOLERANCE * abs(v1):
            g1, t1 = g(v1)
            iterations += 1
            return InflowSolution(v1, t1, g1, iterations, climb_m_s, edgewise_m_s)
    raise InflowError(f"momentum balance did not converge (v = {v1:.6g} m/s, residual {g1:.3g} N "
                      f"after {iterations} iterations)")


def disk_thrust_n(disk: ActuatorDisk, means: MeanBreakdown, scales: ReferenceScales) -> float:
    """T = F . n_up of the cycle-mean total force (N)."""
    nx, nz = disk.normal_up
    return (means.total.x_nd * nx + means.total.z_nd * nz) * scales.force_n


def mean_loads(inflow: InflowModel, insect: InsectParams, model: WingModel, kin: WingKinematicsParams,
               scales: ReferenceScales, u_nd: float = 0.0, w_nd: float = 0.0, q_nd: float = 0.0,
               n_phase: int = DEFAULT_PHASES, induced_m_s: float | None = None,
               start_m_s: float | None = None,
               geometry: CycleGeometry | None = None) -> tuple[MeanBreakdown, InflowSolution | None]:
    """Cycle-mean loads of the wing pair at the body state (u, w, q) with the inflow model.

    ``none``: :func:`cycle_means.mean_breakdown` unchanged, and no solution. ``uniform``:
    with ``induced_m_s`` given, the loads at that (frozen) induced velocity and the momentum
    residual there; otherwise Eq. (1) re-solved at this state from ``start_m_s`` (default: the
    trim value). ``geometry``: see :func:`cycle_means.mean_breakdown`."""
    if not inflow.active:
        return mean_breakdown(model, kin, scales, u_nd, w_nd, q_nd, n_phase, geometry), None
    if inflow.name == "local":
        return _local_mean_loads(inflow, insect, model, kin, scales, u_nd, w_nd, q_nd, n_phase, induced_m_s,
                                 start_m_s, geometry)
    disk = actuator_disk(insect, kin, inflow.induced_power_factor)
    u_ref = scales.velocity_m_s
    climb, edgewise = disk_velocity_m_s(disk, u_nd * u_ref, w_nd * u_ref, q_nd / scales.time_s)
    nx, nz = disk.normal_up
    evaluated: dict[float, MeanBreakdown] = {}

    def at(v: float) -> MeanBreakdown:
        if v not in evaluated:
            evaluated[v] = mean_breakdown(model, kin, scales, u_nd + v * nx / u_ref, w_nd + v * nz / u_ref,
                                          q_nd, n_phase, geometry)
        return evaluated[v]

    if induced_m_s is not None:
        means = at(induced_m_s)
        thrust = disk_thrust_n(disk, means, scales)
        residual = thrust - momentum_thrust_n(disk, induced_m_s, climb, edgewise)
        return means, InflowSolution(float(induced_m_s), float(thrust), float(residual), 0, climb, edgewise)
    start = start_m_s if start_m_s is not None else trim_induced_velocity_m_s(insect, disk)
    solution = solve_induced_velocity(disk, lambda v: disk_thrust_n(disk, at(v), scales), climb, edgewise, start)
    return at(solution.induced_velocity_m_s), solution


def _local_mean_loads(inflow: InflowModel, insect: InsectParams, model: WingModel, kin: WingKinematicsParams,
                      scales: ReferenceScales, u_nd: float, w_nd: float, q_nd: float, n_phase: int,
                      induced_m_s, start_m_s, geometry: CycleGeometry | None):
    """:func:`mean_loads` of the ``local`` model: ``induced_m_s`` / ``start_m_s`` are cell fields
    (S, J) (a float start: that value in every cell; default: the uniform trim value)."""
    geometry = geometry if geometry is not None else cycle_geometry(model, kin, n_phase)
    grid = local_inflow.cell_grid(model, kin, sample_times(kin, n_phase), inflow.n_sectors,
                                  inflow.induced_power_factor)
    body = BodyMotion(u_m_s=scales.velocity_si(u_nd), w_m_s=scales.velocity_si(w_nd), q_rad_s=scales.rate_si(q_nd))
    disk = actuator_disk(insect, kin, inflow.induced_power_factor)
    climb, edgewise = disk_velocity_m_s(disk, float(body.u_m_s), float(body.w_m_s), float(body.q_rad_s))
    shape = grid.area_m2.shape
    if induced_m_s is not None:
        field = np.broadcast_to(np.asarray(induced_m_s, dtype=float), shape)
        motion = local_inflow.body_motion_components(body)
        thrust = local_inflow.cell_thrust_n(grid, model, geometry.geometry, motion, field)
        cell_climb, cell_edgewise = local_inflow.cell_velocities(grid, body)
        residual = thrust - local_inflow.momentum_thrust_n(grid, field, cell_climb, cell_edgewise)[0]
        iterations, pair_thrust = 0, 2.0 * float(np.sum(thrust))
        worst = float(residual.flat[np.argmax(np.abs(residual))])
    else:
        start = start_m_s if start_m_s is not None else trim_induced_velocity_m_s(insect, disk)
        start = np.broadcast_to(np.asarray(start, dtype=float), shape)
        try:
            field, pair_thrust, worst, iterations = local_inflow.solve_cells(grid, model, geometry.geometry, body,
                                                                             start)
        except ValueError as error:
            raise InflowError(str(error)) from None
    means = mean_breakdown(model, kin, scales, u_nd, w_nd, q_nd, n_phase, geometry,
                           air=local_inflow.strip_air(grid, field))
    return means, InflowSolution(local_inflow.disk_mean(grid, field), pair_thrust, worst, iterations, climb,
                                 edgewise, np.array(field))
