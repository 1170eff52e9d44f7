"""The records of the offline analysis: what it reads (the decoded streams of one bag) and what it
returns (segments, predictions, the live-vs-offline comparison, :class:`BagAnalysis`).

Plain frozen dataclasses of arrays and numbers: no rclpy, no mcap (``insect-hover analyze-bag``
decodes the MCAP file into :class:`BagStreams` in :mod:`insect_sim.cli.analyze_bag`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from insect_aero.insects import InsectParams
from insect_aero.nondim import ReferenceScales

from insect_stability.linear_model import EigenAnalysis

STATUS_OK = "ok"
SOURCE_DERIVATIVES = 0
SOURCE_IDENTIFIED = 1
#: Live and offline estimates agree within rounding when every live report is reproduced (same
#: stamp, n_samples and converged flag) and the eigenvalues (relative to the largest |lambda|)
#: and A (relative to its largest entry) differ by at most this. The live numbers may come from
#: another machine, where least squares, logm and BLAS round differently. Measured sensitivity to
#: rounding (docs/offline_analysis.md, "Rounding"; bags/hoverfly_seg10.mcap, stroboscopic, 37
#: reports): every recorded deviation perturbed by 1 ulp moves the eigenvalues by up to 8e-13 and
#: A by up to 3.8e-12 (4 ulps: 1.2e-12 and 5e-12); one sample changed by 1e-9 (relative) moves
#: them by 1.6e-6 and 6.7e-6. The tolerance sits ~200x above the first, ~1000x below the second.
AGREEMENT_TOLERANCE = 1e-9
#: verdicts of the live-vs-offline comparison
VERDICT_IDENTICAL = "IDENTICAL"                      # every difference exactly 0
VERDICT_WITHIN_ROUNDING = "IDENTICAL WITHIN ROUNDING"  # nonzero, within AGREEMENT_TOLERANCE
VERDICT_DIFFERENT = "DIFFERENT"


class BagAnalysisError(ValueError):
    """The streams of the bag cannot be analysed (missing data, another insect, ...)."""


# ------------------------------------------------------------------------------ input records

@dataclass(frozen=True)
class StateStream:
    """``/insect/body_state`` in bag order; ``order`` = the message's position in the file."""
    order: np.ndarray            # (N,) int
    stamp_ns: np.ndarray         # (N,) int
    step: np.ndarray             # (N,) int
    wingbeat_index: np.ndarray   # (N,) int
    phase: np.ndarray            # (N,)
    x_nd: np.ndarray             # (N, 4): u_nd, w_nd, q_nd, theta_rad
    time_nd: np.ndarray          # (N,)
    status: tuple                # (N,) str
    #: (N, 4) BodyState du_nd, dw_nd, dq_nd, dtheta_rad (the dynamics node's own deviation from
    #: the periodic orbit)
    dx_nd: np.ndarray

    def __len__(self) -> int:
        return int(self.step.shape[0])


@dataclass(frozen=True)
class EventRecord:
    order: int
    stamp_ns: int
    event_id: int
    effective_step: int
    du_nd: float
    dw_nd: float
    dq_nd: float
    dtheta_rad: float
    description: str


@dataclass(frozen=True)
class ReportRecord:
    """One ``StabilityReport``."""
    order: int
    stamp_ns: int
    insect: str
    source: int
    method: str
    a_matrix_nd: np.ndarray      # (4, 4)
    eigenvalues_uc: tuple        # complex, one per mode (pairs by their Im > 0 member)
    kinds: tuple
    fit_quality: float
    converged: bool
    n_samples: int


@dataclass(frozen=True)
class BagStreams:
    path: str
    states: StateStream
    events: tuple                # EventRecord, bag order
    identified: tuple            # ReportRecord, bag order
    derivatives: tuple           # ReportRecord
    topics: dict = field(default_factory=dict)   # name -> {"type": ..., "messages": ...}
    controls: tuple = ()         # offline.closed_loop.ControlRecord, bag order (a run with the controller)
    closed_loop: tuple = ()      # offline.closed_loop.ClosedLoopRecord, bag order

    @property
    def insect_name(self) -> str | None:
        for rep in self.derivatives + self.identified:
            if rep.insect:
                return rep.insect
        return None


# ------------------------------------------------------------------------------ results

@dataclass(frozen=True)
class Prediction:
    model: str                   # "derivatives", "identified (stroboscopic)", ...
    t_nd: np.ndarray             # (M,) from the segment's first phase-0 sample
    dx: np.ndarray               # (M, 4)
    strobe_error: float          # RMS(measured - predicted) / RMS(measured) at phase-0 samples


@dataclass(frozen=True)
class Segment:
    index: int
    event: EventRecord
    steps: np.ndarray
    t_nd: np.ndarray             # time since the event step, c/U
    dx: np.ndarray               # (K, 4) deviation from the periodic orbit
    strobe: np.ndarray           # indices into steps of the phase-0 samples
    predictions: tuple           # Prediction
    excluded: int = 0            # states of the segment left out: status not "ok" (nonlinear, diverged)

    @property
    def label(self) -> str:
        d = self.event
        for name, v in (("du", d.du_nd), ("dw", d.dw_nd), ("dq", d.dq_nd), ("dθ", d.dtheta_rad)):
            if v != 0.0:
                return f"segment {self.index + 1}: {name} = {v:g}"
        return f"segment {self.index + 1}: {d.description}"


@dataclass(frozen=True)
class LiveComparison:
    method: str
    live_reports: int
    matched: int
    max_eigenvalue_difference: float      # max |Δλ| (U/c) over matched reports
    max_a_difference: float               # max |ΔA| entries
    max_relative_difference: float        # max |Δλ| / max|λ|
    max_a_relative_difference: float      # max |ΔA| / max|A|
    verdict: str                          # VERDICT_IDENTICAL, _WITHIN_ROUNDING or _DIFFERENT
    last_live_eigenvalues_uc: tuple
    last_offline_eigenvalues_uc: tuple
    last_stamp_ns: int | None
    converged_live: bool | None
    converged_offline: bool | None
    differing_stamps_ns: tuple = ()       # stamps of live reports not reproduced (or unmatched)

    @property
    def identical(self) -> bool:
        """Bit for bit (expected where the bag was recorded)."""
        return self.verdict == VERDICT_IDENTICAL

    @property
    def agree(self) -> bool:
        """Identical, or within the rounding sensitivity (another machine, another BLAS)."""
        return self.verdict in (VERDICT_IDENTICAL, VERDICT_WITHIN_ROUNDING)


@dataclass(frozen=True)
class BagAnalysis:
    path: str
    insect: InsectParams
    insect_source: str                    # "bag" or "--insect"
    scales: ReferenceScales
    steps_per_wingbeat: int
    period_nd: float
    wingbeats: float
    estimates: dict                       # method -> OnlineEstimate (all data)
    identified: dict                      # method -> EigenAnalysis
    derivatives: EigenAnalysis | None
    derivatives_source: str
    live: LiveComparison | None
    segments: tuple
    paper_table4: dict | None
    topics: dict
    notes: tuple = ()
    #: the closed-loop estimator replayed vs its live reports (offline.closed_loop; None: no
    #: closed-loop reports in the bag, or no law given)
    closed_loop: object = None

    def models(self) -> dict:
        """label -> A for the predictions / comparison: derivatives first."""
        return model_matrices(self.derivatives, self.identified)


def model_matrices(derivatives: EigenAnalysis | None, identified: dict) -> dict:
    """label -> A of each linear model (derivatives first, then each identified method)."""
    out = {}
    if derivatives is not None:
        out["derivatives"] = derivatives.system_matrix_nd
    for method, eig in identified.items():
        out[f"identified ({method})"] = eig.system_matrix_nd
    return out


def paper_table4_eigenvalues(table4: dict | None) -> list[complex]:
    """Table 4 (U/c) as eigenvalues: the pair (both signs), mode 2, mode 3."""
    if not table4:
        return []
    lam = complex(table4["mode1_real_Uc"], table4["mode1_imag_Uc"])
    return [lam, lam.conjugate(), complex(table4["mode2_Uc"], 0.0), complex(table4["mode3_Uc"], 0.0)]
