"""The ``paper_derivatives`` aero model: the wingbeat-periodic blade-element loads along the
periodic orbit of the blade-element model, plus the paper's Table 3 derivatives (Sun, Wang &
Xiong 2007, dimensional, about the body centre of mass) times the deviation from that orbit:

    F(t, x) = F_BE(t, x_o(t)) + D (x - x_o(t)),   x = (u, w, q),   D = [[X_u X_w X_q], [Z_. ], [M_. ]]

so the aerodynamic Jacobian is the constant D and the cycle-averaged aerodynamics are the
paper's linear model exactly; what the wingbeat-resolved dynamics add (the wing's inertia, the
periodic forcing and the orbit's oscillation) is the paper's rigid-body approximation (§3.3),
measured by identifying A from the responses (``rigid_body_check``) and comparing its
eigenvalues with those of A from Table 3 (which reproduce Table 4).

x_o(t) is the trigonometric interpolant of the orbit's step samples (exact at the step times;
the RK4 stage times in between): at x = x_o(t) the loads are the blade-element ones, so x_o is
(up to that interpolation) also an orbit of this model; the identification uses this model's own
orbit, found by shooting as for the blade-element model.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from insect_aero.insects import PAPER_INSECTS
from insect_aero.nondim import ReferenceScales
from insect_stability.derivatives import compute_derivatives

from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY

AERO_MODELS = ("blade_element", "paper_derivatives")


@dataclass(frozen=True)
class DeviationLoads:
    """Periodic reference state x_o(t) of one wingbeat and the constant derivative matrix D."""

    derivatives_si: np.ndarray     # (3, 3): rows X (N), Z (N), M (N m); columns u, w (m/s), q (rad/s)
    period_s: float
    coefficients: np.ndarray       # (3, N//2 + 1) complex: rfft of (u, w, q) over the N step samples / N
    n_samples: int

    def reference(self, t_s: float) -> tuple[float, float, float]:
        """x_o(t): the trigonometric interpolant (real, exact at the N step samples)."""
        n = self.n_samples
        k = np.arange(self.coefficients.shape[1])
        weight = np.full(k.shape, 2.0)
        weight[0] = 1.0
        if n % 2 == 0:
            weight[-1] = 1.0        # the Nyquist term: cos at the samples, counted once
        phase = np.exp(2j * np.pi * k * (t_s / self.period_s))
        if n % 2 == 0:
            phase[-1] = np.cos(2 * np.pi * k[-1] * (t_s / self.period_s))
        x = np.real(self.coefficients * phase) @ weight
        return float(x[0]), float(x[1]), float(x[2])

    def loads(self, base, reference, u, w, q):
        """(F_x, F_z, M_y) of the model: ``base`` (the blade-element loads at ``reference`` =
        x_o(t)) plus D (x - x_o(t)); floats or arrays (B,), the one formula of the stepper and
        the aero node."""
        u0, w0, q0 = reference
        du, dw, dq = u - u0, w - w0, q - q0
        d = self.derivatives_si
        return tuple(b + d[i, 0] * du + d[i, 1] * dw + d[i, 2] * dq for i, b in enumerate(base))


def paper_derivative_matrix_si(insect_name: str, scales: ReferenceScales) -> np.ndarray:
    """D from the paper's Table 3 (non-dimensional: X+ = X / (1/2 rho U^2 S_t), u+ = u / U,
    q+ = q c / U, M+ = M / (1/2 rho U^2 S_t c)) in SI units."""
    from insect_stability.paper import paper_derivatives
    if insect_name not in PAPER_INSECTS:
        raise ValueError(f"the paper has no Table 3 derivatives for {insect_name!r} "
                         f"(paper insects: {', '.join(PAPER_INSECTS)})")
    d = paper_derivatives(insect_name)
    per_u, per_q = 1.0 / scales.velocity_m_s, scales.time_s
    rows = ((d.Xu, d.Xw, d.Xq, scales.force_n), (d.Zu, d.Zw, d.Zq, scales.force_n),
            (d.Mu, d.Mw, d.Mq, scales.moment_nm))
    return np.array([[du * f * per_u, dw * f * per_u, dq * f * per_q] for du, dw, dq, f in rows])


def deviation_loads(derivatives_si: np.ndarray, orbit_samples_si: np.ndarray, period_s: float) -> DeviationLoads:
    """From the orbit's step samples (N + 1, 6) over one wingbeat (the last = the first)."""
    x = np.asarray(orbit_samples_si, dtype=float)[:-1, :3]
    n = x.shape[0]
    return DeviationLoads(np.array(derivatives_si, dtype=float), float(period_s),
                          np.fft.rfft(x, axis=0).T / n, n)


def with_paper_derivatives(system, orbit, insect_name: str):
    """The body + wing system with the ``paper_derivatives`` loads about ``orbit`` (a periodic
    orbit of the blade-element ``system``)."""
    d = paper_derivative_matrix_si(insect_name, system.scales)
    return dataclasses.replace(system, deviation_loads=deviation_loads(d, orbit.samples, system.period_s))


@dataclass(frozen=True)
class InflowShift:
    """The uniform induced velocity in the wingbeat-resolved loads, quasi-steady in the body
    state: v(x) = v_trim + dv/du u + dv/dw w + dv/dq q (the tangents of the momentum solve at
    trim, ``DerivativeResult.induced_velocity_slopes``), the strips seeing the body velocity
    V + v n_up as in ``insect_aero.inflow``. Quasi-steady because the wake's response time (the
    time the induced flow needs to cross the disk, ~R / v: 1-2 wingbeats) is short against the
    body modes (tens of wingbeats); linear because the cycle-averaged model's derivatives are
    tangents, so to first order the simulation's aerodynamics average to the analysed ones."""

    induced_m_s: float
    slopes_si: tuple[float, float, float]    # dv/du, dv/dw (-), dv/dq (m/s per rad/s)
    normal_up: tuple[float, float]

    def shifted(self, u, w, q):
        """(u, w) the strips see: V + v(x) n_up."""
        v = self.induced_m_s + self.slopes_si[0] * u + self.slopes_si[1] * w + self.slopes_si[2] * q
        return u + v * self.normal_up[0], w + v * self.normal_up[1]


def with_uniform_inflow(system, trim, derivative_result):
    """The body + wing system with the uniform inflow of ``trim`` (solved with it) and the
    induced-velocity slopes of its derivative series."""
    from insect_aero.inflow import actuator_disk
    if trim.inflow.name != "uniform":
        raise ValueError(f"the wingbeat-resolved simulation takes the uniform inflow only, not {trim.inflow.label!r}")
    sc = system.scales
    su, sw, sq = derivative_result.induced_velocity_slopes
    disk = actuator_disk(system.insect, trim.kinematics, trim.inflow.induced_power_factor)
    shift = InflowShift(float(trim.induced_velocity_m_s), (float(su), float(sw), float(sq) * sc.velocity_m_s * sc.time_s),
                        tuple(float(v) for v in disk.normal_up))
    return dataclasses.replace(system, inflow_shift=shift)


def with_local_inflow(system, trim, derivative_result):
    """The body + wing system with the ``local`` cell field of ``trim`` (solved with it),
    linearised in the body state with the cell-field slopes of its derivative series
    (``insect_aero.local_inflow.LinearisedField``)."""
    from insect_aero.local_inflow import linearised_field
    if trim.inflow.name != "local" or trim.induced_field_m_s is None:
        raise ValueError(f"with_local_inflow takes a trim solved with the local inflow, not {trim.inflow.label!r}")
    slopes = derivative_result.induced_field_slopes
    if slopes is None:
        raise ValueError("with_local_inflow: the derivative series have no cell-field slopes")
    sc = system.scales
    # d(v/U)/d(u+), d(v/U)/d(w+) are SI ratios; d(v/U)/d(q+) times U c/U = c (m/s per rad/s)
    slopes_si = np.stack([slopes[0], slopes[1], slopes[2] * sc.velocity_m_s * sc.time_s])
    field = linearised_field(trim.kinematics, trim.inflow.n_sectors, trim.induced_field_m_s, slopes_si)
    return dataclasses.replace(system, local_inflow=field)


def simulation_inflow(spec: str, aero: str = "blade_element"):
    """The inflow of the wingbeat-resolved simulation (``simulate|identify|launch --inflow``, the
    aero node's ``inflow``): ``none``, ``uniform[:K]`` or ``local[:K[:N]]``; ValueError naming the
    reason otherwise (``paper_derivatives`` takes the paper's derivatives as they are, so no
    inflow with it)."""
    from insect_aero.inflow import inflow_from_spec
    model = inflow_from_spec(spec)
    if model.active and aero == "paper_derivatives":
        raise ValueError(f"inflow {spec!r}: paper_derivatives takes the paper's derivatives as they are")
    return model


def check_aero(aero: str, insect_name: str) -> None:
    """ValueError unless ``aero`` is a model the simulation has for this insect (the paper's Table 3
    exists for the four paper insects only, by built-in name)."""
    if aero not in AERO_MODELS:
        raise ValueError(f"unknown aero model {aero!r}: choose one of {', '.join(AERO_MODELS)}")
    if aero == "paper_derivatives" and insect_name not in PAPER_INSECTS:
        raise ValueError(f"paper_derivatives: the paper has no Table 3 for {insect_name!r} "
                         f"(paper insects: {', '.join(PAPER_INSECTS)})")


def with_load_model(system, trim, aero: str = "blade_element", paper_name: str | None = None,
                    scheme: str = "coupled", load_mode: str = DEFAULT_LOAD_STRATEGY):
    """The body + wing ``system`` of ``trim`` with the loads the simulation runs: the uniform or
    local inflow when ``trim`` was solved with it (``with_uniform_inflow``, ``with_local_inflow``),
    the ``paper_derivatives`` loads about the blade-element periodic orbit of ``scheme``/``load_mode``. One construction
    for ``simulate``, ``identify`` and every node of the graph (``graph/sim_setup.py``), so the
    bus and the in-process runs integrate the same model."""
    check_aero(aero, paper_name or system.insect.name)
    if trim.inflow.active:
        if aero == "paper_derivatives":
            raise ValueError("paper_derivatives takes the paper's derivatives as they are: no inflow with it")
        derivative_result = compute_derivatives(system.insect, trim)
        if trim.inflow.name == "local":
            system = with_local_inflow(system, trim, derivative_result)
        else:
            system = with_uniform_inflow(system, trim, derivative_result)
    if aero == "paper_derivatives":
        orbit = find_periodic_orbit(system, scheme=scheme, load_mode=load_mode)
        system = with_paper_derivatives(system, orbit, paper_name or system.insect.name)
    return system
