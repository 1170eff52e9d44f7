"""Linearised longitudinal model and its natural modes (Sun, Wang & Xiong 2007, §2.3, §2.7, §3.2).

State order (du+, dw+, dq+, dtheta), time in units of c/U (paper Eq. 27). The system matrix of
Eq. (28) is built from the nine derivatives of Table 3 and the reference scales (m+, I_y+, g+):

    A = [[Xu/m, Xw/m, Xq/m, -g],
         [Zu/m, Zw/m, Zq/m,  0],
         [Mu/I, Mw/I, Mq/I,  0],
         [ 0,    0,    1,    0]]

:func:`analyse_matrix` is generic: it analyses any 4x4 A in these units (from the derivatives,
from identification on simulated responses, or from the paper) and returns an
:class:`EigenAnalysis` of frozen :class:`Mode` records:

* eigenvalues in U/c units, in units of the wingbeat frequency n (Table 4, in parentheses) and
  in 1/s;
* eigenvectors normalised so that dtheta = 1 (phase 0), given as magnitude and phase in degrees
  in [0, 360) as in Table 5 (which prints e.g. 248 and 326);
* the mode kind (Eigenmode.msg KIND_* strings): a complex pair is ``unstable_oscillatory``
  (Re > 0) or ``stable_oscillatory``; a positive real root is ``divergence``; of the negative
  real roots the most negative is ``fast_subsidence`` and the others ``slow_subsidence``;
* the paper's mode numbers (§3.2): oscillatory modes first (most unstable first), then the
  stable real roots from fast to slow, then divergences -- for the paper's insects mode 1 = the
  unstable oscillatory pair, mode 2 = fast subsidence, mode 3 = slow subsidence;
* period 2 pi / omega and time to double or half ln 2 / |Re| (§2.7 writes 0.693 / |Re|), in
  seconds and in wingbeats;
* the §3.3.1 rigid-body check: the largest |lambda| / n against the wingbeat circular frequency
  2 pi (in n units), and their ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insect_aero.nondim import ReferenceScales

from .derivatives import StabilityDerivatives
from .reporting.formatting import json_number, json_pair

STATE_NAMES = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad")

KIND_UNSTABLE_OSCILLATORY = "unstable_oscillatory"
KIND_STABLE_OSCILLATORY = "stable_oscillatory"
KIND_FAST_SUBSIDENCE = "fast_subsidence"
KIND_SLOW_SUBSIDENCE = "slow_subsidence"
KIND_DIVERGENCE = "divergence"

#: A root is treated as complex if |Im| exceeds this fraction of the largest |lambda| (numpy
#: returns exactly conjugate pairs and exactly real roots for a real matrix; this only guards
#: against a pair split by round-off at a double root).
COMPLEX_RELATIVE_TOLERANCE = 1e-9
#: §2.7: time to double or half = 0.693 / |Re| ; 0.693 is ln 2 to three figures.
LN2 = math.log(2.0)
#: §3.3.1: the wingbeat circular frequency in units of n.
WINGBEAT_CIRCULAR_FREQUENCY_N = 2.0 * math.pi


def system_matrix(derivatives: StabilityDerivatives, scales: ReferenceScales) -> np.ndarray:
    """The system matrix A of Eq. (28), non-dimensional (time unit c/U).

    m+ = ``scales.mass_nd`` (the whole insect, as the paper's m_bd+ in Eq. 28), I+ =
    ``scales.inertia_nd``, g+ = ``scales.gravity_nd``.
    """
    d = derivatives
    m = scales.mass_nd
    inertia = scales.inertia_nd
    g = scales.gravity_nd
    return np.array([
        [d.Xu / m, d.Xw / m, d.Xq / m, -g],
        [d.Zu / m, d.Zw / m, d.Zq / m, 0.0],
        [d.Mu / inertia, d.Mw / inertia, d.Mq / inertia, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ])


def input_matrix(control_derivatives: np.ndarray, scales: ReferenceScales) -> np.ndarray:
    """The input matrix B of dx/dt = A x + B u (state order of Eq. 27, time unit c/U, inputs in
    rad) from the (3, m) control derivatives (rows X+, Z+, M+): the columns of Eq. (28)'s force and
    moment rows, B = [[X_d/m], [Z_d/m], [M_d/I], [0]] (the inputs do not enter dtheta/dt = q)."""
    d = np.asarray(control_derivatives, dtype=float)
    if d.ndim != 2 or d.shape[0] != 3:
        raise ValueError(f"control derivatives must be (3, m), got shape {d.shape}")
    return np.vstack([d[0] / scales.mass_nd, d[1] / scales.mass_nd, d[2] / scales.inertia_nd,
                      np.zeros(d.shape[1])])


def input_matrix_si(b_nd: np.ndarray, scales: ReferenceScales) -> np.ndarray:
    """B in SI: states (u m/s, w m/s, q rad/s, theta rad), time in s, inputs in rad. With
    x_SI = diag(U, U, U/c, 1) x+ and t = (c/U) t+: B_SI = diag(U, U, U/c, 1) B+ / (c/U)."""
    t = scales.time_s
    row = np.array([scales.velocity_m_s, scales.velocity_m_s, 1.0 / t, 1.0]) / t
    return np.asarray(b_nd, dtype=float) * row[:, None]


def system_matrix_si(a_nd: np.ndarray, scales: ReferenceScales) -> np.ndarray:
    """A in SI (the state scaling of :func:`input_matrix_si`): D A+ D^-1 / (c/U)."""
    t = scales.time_s
    d = np.array([scales.velocity_m_s, scales.velocity_m_s, 1.0 / t, 1.0])
    return (d[:, None] * np.asarray(a_nd, dtype=float) / d[None, :]) / t


@dataclass(frozen=True)
class Mode:
    """One natural mode (a real root, or one complex pair represented by its Im > 0 member)."""

    number: int                      # paper numbering (1 = first oscillatory pair, ...)
    kind: str                        # one of the KIND_* strings
    eigenvalue_uc: complex           # units of U/c
    eigenvalue_n: complex            # units of the wingbeat frequency n
    eigenvalue_per_s: complex        # 1/s
    eigenvector: np.ndarray          # complex (4,), normalised (see ``normalised_to``)
    normalised_to: str               # "dtheta" (Table 5), or the largest component if dtheta ~ 0
    period_s: float                  # 2 pi / omega; nan for a real root
    period_wingbeats: float
    time_to_double_or_half_s: float  # ln 2 / |Re| ; inf for Re = 0
    time_to_double_or_half_wingbeats: float
    doubles: bool                    # True if the mode grows (Re > 0)

    @property
    def oscillatory(self) -> bool:
        return self.eigenvalue_uc.imag != 0.0

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.eigenvector)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phases of the eigenvector components in degrees, in [0, 360) as in Table 5."""
        return phase_deg_0_360(self.eigenvector)


@dataclass(frozen=True)
class EigenAnalysis:
    source: str                      # e.g. "derivatives", "paper Table 3", "identified"
    system_matrix_nd: np.ndarray     # (4, 4), time unit c/U
    eigenvalues_uc: np.ndarray       # complex (4,), ordered as the modes (pair: +Im then -Im)
    eigenvalues_n: np.ndarray
    eigenvalues_per_s: np.ndarray
    modes: tuple[Mode, ...]
    time_unit_s: float               # c/U
    wingbeat_frequency_hz: float     # n
    largest_eigenvalue_over_n: float  # §3.3.1: max |lambda| / n
    rigid_body_ratio: float           # 2 pi / (max |lambda| / n); paper: > 30 HF/DF/BB, ~8 CF/HM

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues_uc.real < 0.0))

    def mode(self, number: int) -> Mode:
        for m in self.modes:
            if m.number == number:
                return m
        raise KeyError(f"no mode {number} (modes: {[m.number for m in self.modes]})")

    def modes_of_kind(self, kind: str) -> tuple[Mode, ...]:
        return tuple(m for m in self.modes if m.kind == kind)


def phase_deg_0_360(values: np.ndarray) -> np.ndarray:
    """arg(values) in degrees, in [0, 360); exact zeros and round-off just below 360 give 0."""
    phase = np.degrees(np.angle(np.asarray(values, dtype=complex))) % 360.0
    phase = np.where(phase >= 360.0 - 1e-9, 0.0, phase)
    return phase + 0.0  # turns -0.0 into 0.0


def _normalise(vector: np.ndarray) -> tuple[np.ndarray, str]:
    """Scale so dtheta = 1 (Table 5); if dtheta is ~0 (a mode with no pitch), the largest
    component is set to 1 instead and named."""
    v = np.asarray(vector, dtype=complex)
    if abs(v[3]) > 1e-12 * float(np.max(np.abs(v))):
        return v / v[3], "dtheta"
    k = int(np.argmax(np.abs(v)))
    return v / v[k], STATE_NAMES[k].rsplit("_", 1)[0]


def _timing(rate_uc: complex, scales_time_s: float, n_hz: float):
    rate_per_s = rate_uc / scales_time_s
    omega = abs(rate_per_s.imag)
    period_s = 2.0 * math.pi / omega if rate_uc.imag != 0.0 else math.nan
    re = abs(rate_per_s.real)
    t2_s = LN2 / re if re > 0.0 else math.inf
    return period_s, period_s * n_hz, t2_s, t2_s * n_hz


def analyse_matrix(a_matrix: np.ndarray, scales: ReferenceScales, source: str = "matrix") -> EigenAnalysis:
    """Eigen-analysis of a 4x4 system matrix in the units of Eq. (27) (time unit c/U).

    Works for any A (derivative-based, identified or the paper's); raises ``ValueError`` for a
    matrix that is not a finite real 4x4 array.
    """
    a = np.array(a_matrix, dtype=float)
    if a.shape != (4, 4):
        raise ValueError(f"system matrix must be 4x4, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("system matrix has non-finite entries")
    t_s = scales.time_s
    n_hz = scales.wingbeat_frequency_hz
    values, vectors = np.linalg.eig(a)
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    tol = COMPLEX_RELATIVE_TOLERANCE * max(scale, np.finfo(float).tiny)

    oscillatory, real = [], []
    for k, lam in enumerate(values):
        if abs(lam.imag) > tol:
            if lam.imag > 0.0:
                oscillatory.append((complex(lam), vectors[:, k]))
        else:
            real.append((complex(lam.real, 0.0), np.real(vectors[:, k]).astype(complex)))
    oscillatory.sort(key=lambda p: -p[0].real)            # most unstable first
    stable_real = sorted((p for p in real if p[0].real < 0.0), key=lambda p: p[0].real)
    divergent = sorted((p for p in real if p[0].real >= 0.0), key=lambda p: -p[0].real)

    entries = []
    for lam, vec in oscillatory:
        kind = KIND_UNSTABLE_OSCILLATORY if lam.real > 0.0 else KIND_STABLE_OSCILLATORY
        entries.append((kind, lam, vec))
    for i, (lam, vec) in enumerate(stable_real):
        entries.append((KIND_FAST_SUBSIDENCE if i == 0 else KIND_SLOW_SUBSIDENCE, lam, vec))
    for lam, vec in divergent:
        entries.append((KIND_DIVERGENCE, lam, vec))

    modes = []
    ordered = []
    for number, (kind, lam, vec) in enumerate(entries, start=1):
        v, normalised_to = _normalise(vec)
        period_s, period_wb, t2_s, t2_wb = _timing(lam, t_s, n_hz)
        modes.append(Mode(number, kind, lam, scales.uc_to_n(lam), scales.uc_to_per_s(lam), v,
                          normalised_to, period_s, period_wb, t2_s, t2_wb, lam.real > 0.0))
        ordered.append(lam)
        if lam.imag != 0.0:
            ordered.append(lam.conjugate())
    eig_uc = np.array(ordered, dtype=complex)
    eig_n = np.array([scales.uc_to_n(x) for x in eig_uc], dtype=complex)
    eig_s = np.array([scales.uc_to_per_s(x) for x in eig_uc], dtype=complex)
    largest_n = float(np.max(np.abs(eig_n)))
    ratio = WINGBEAT_CIRCULAR_FREQUENCY_N / largest_n if largest_n > 0.0 else math.inf
    a.setflags(write=False)
    return EigenAnalysis(source, a, eig_uc, eig_n, eig_s, tuple(modes), t_s, n_hz, largest_n, ratio)


def analyse_derivatives(derivatives: StabilityDerivatives, scales: ReferenceScales,
                        source: str = "derivatives") -> EigenAnalysis:
    """A from Eq. (28), then :func:`analyse_matrix`."""
    return analyse_matrix(system_matrix(derivatives, scales), scales, source=source)


def mode_to_json(mode: Mode) -> dict:
    return {
        "number": mode.number,
        "kind": mode.kind,
        "eigenvalue_Uc": json_pair(mode.eigenvalue_uc),
        "eigenvalue_n": json_pair(mode.eigenvalue_n),
        "eigenvalue_per_s": json_pair(mode.eigenvalue_per_s),
        "period_s": json_number(mode.period_s),
        "period_wingbeats": json_number(mode.period_wingbeats),
        "time_to_double_or_half_s": json_number(mode.time_to_double_or_half_s),
        "time_to_double_or_half_wingbeats": json_number(mode.time_to_double_or_half_wingbeats),
        "doubles": bool(mode.doubles),
        "eigenvector": {
            "order": list(STATE_NAMES),
            "normalised_to": mode.normalised_to,
            "magnitude": [float(x) for x in mode.magnitude],
            "phase_deg": [float(x) for x in mode.phase_deg],
        },
    }


def eigen_to_json(analysis: EigenAnalysis) -> dict:
    """The eigen fields of the ``--json`` output (no NaN/inf: those become null)."""
    return {
        "source": analysis.source,
        "system_matrix_nd": [[float(x) for x in row] for row in analysis.system_matrix_nd],
        "eigenvalues_Uc": [json_pair(z) for z in analysis.eigenvalues_uc],
        "eigenvalues_n": [json_pair(z) for z in analysis.eigenvalues_n],
        "eigenvalues_per_s": [json_pair(z) for z in analysis.eigenvalues_per_s],
        "modes": [mode_to_json(m) for m in analysis.modes],
        "largest_eigenvalue_over_n": json_number(analysis.largest_eigenvalue_over_n),
        "wingbeat_circular_frequency_over_n": WINGBEAT_CIRCULAR_FREQUENCY_N,
        "rigid_body_ratio": json_number(analysis.rigid_body_ratio),
        "stable": analysis.stable,
    }
