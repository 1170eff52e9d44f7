"""Stability estimator node: identifies A online from the body-state stream and the disturbance
events, and publishes the eigenmodes whenever the estimate updates (once per wingbeat after
enough data) on ``stability/identified``, with the fit quality and a converged flag.
A body state with status "diverged" (the dynamics node's last, when the run diverged) ends
the estimate: the last report is republished with ``converged`` false, and no later one is
converged. The derivative-based A and its modes (trim -> derivative series -> Eq. 28, the same library
code as ``insect-hover analyze``; with ``aero`` paper_derivatives the paper's Table 3, with
``inflow`` uniform the derivatives of that inflow model: what ``identify`` compares with) go to
``stability/derivatives`` (latched; relative names, in the node's namespace).

A thin adapter over :class:`insect_stability.online_estimator.OnlineEstimator` and
:func:`insect_stability.linear_model.analyse_matrix`.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.serialization import serialize_message

from insect_aero.insects import load_insect
from insect_sim.graph.cdr import serialize_canonical
from insect_sim.graph.contract import (DEFAULT_NAMESPACE, LATCHED_QOS, LOCKSTEP_QOS, TOPIC_DERIVATIVE_MODES, TOPIC_EVENTS,
                                       TOPIC_IDENTIFIED, TOPIC_STATE)
from insect_sim.graph.endpoints import LateSubscription
from insect_sim.graph.process import ParameterError, parameter_value, run_nodes
from insect_sim.graph.sim_setup import declare_aero, declare_inflow, declare_insect, declare_steps_per_wingbeat
from insect_sim.dynamics.paper_loads import check_aero, simulation_inflow
from insect_sim.dynamics.rigid_body_check import reference_matrix
from insect_aero.nondim import reference_scales
from insect_msgs.msg import BodyState, DisturbanceEvent, Eigenmode, StabilityReport

from insect_stability.linear_model import EigenAnalysis, analyse_matrix
from insect_stability.online_estimator import (DEFAULT_METHOD, DEFAULT_MIN_EVENTS, DEFAULT_RANGE_ND, DEFAULT_TOLERANCE,
                                             METHODS, OnlineEstimator)
from insect_stability.trim import TrimError, solve_trim


def eigenmode_msgs(analysis: EigenAnalysis) -> list[Eigenmode]:
    out = []
    for mode in analysis.modes:
        lam = mode.eigenvalue_uc
        out.append(Eigenmode(
            kind=mode.kind, real_per_s=mode.eigenvalue_per_s.real, imag_per_s=mode.eigenvalue_per_s.imag,
            real_uc=lam.real, imag_uc=lam.imag, real_n=mode.eigenvalue_n.real, imag_n=mode.eigenvalue_n.imag,
            period_s=float(mode.period_s), time_to_double_or_half_s=float(mode.time_to_double_or_half_s),
            doubles=bool(mode.doubles), eigenvector_magnitude=[float(v) for v in mode.magnitude],
            eigenvector_phase_deg=[float(v) for v in mode.phase_deg]))
    return out


def report_msg(analysis: EigenAnalysis, insect: str, source: int, method: str, stamp,
               fit_quality: float = math.nan, converged: bool = False, n_samples: int = 0) -> StabilityReport:
    msg = StabilityReport(insect=insect, source=source, method=method,
                          a_matrix_nd=[float(v) for v in np.asarray(analysis.system_matrix_nd).ravel()],
                          modes=eigenmode_msgs(analysis), fit_quality=float(fit_quality),
                          converged=bool(converged), n_samples=int(n_samples),
                          largest_eigenvalue_over_n=float(analysis.largest_eigenvalue_over_n))
    msg.header.stamp = stamp
    msg.header.frame_id = "body"
    return msg


class EstimatorNode(Node):
    def __init__(self, **kwargs):
        # in /insect unless told otherwise (``-r __ns:=/hf`` on the command line wins)
        super().__init__("stability_estimator", **{"namespace": DEFAULT_NAMESPACE, **kwargs})
        insect_name = declare_insect(self)
        spw = declare_steps_per_wingbeat(self)
        method = self.declare_parameter("method", DEFAULT_METHOD, ParameterDescriptor(
            description=f"identification method: one of {METHODS}", read_only=True)).value
        tolerance = self.declare_parameter("convergence_tolerance", DEFAULT_TOLERANCE, ParameterDescriptor(
            description="relative eigenvalue change over the window below which the estimate is converged",
            read_only=True, floating_point_range=[FloatingPointRange(from_value=1e-6, to_value=1.0, step=0.0)])).value
        range_nd = self.declare_parameter("identification_range_nd", DEFAULT_RANGE_ND, ParameterDescriptor(
            description="largest |du+|, |dw+|, |dq+| used in the fit (|dtheta| up to 2.5 times it)",
            read_only=True, floating_point_range=[FloatingPointRange(from_value=1e-4, to_value=0.1, step=0.0)])).value
        min_events = self.declare_parameter("min_events", DEFAULT_MIN_EVENTS, ParameterDescriptor(
            description="disturbance segments needed before the estimate may be called converged",
            read_only=True, integer_range=[IntegerRange(from_value=1, to_value=1000, step=1)])).value
        if method not in METHODS:
            raise ParameterError(f"parameter method: {method!r} is not one of {', '.join(METHODS)}")
        inflow_spec, aero = declare_inflow(self), declare_aero(self)
        with parameter_value("aero"):
            check_aero(aero, insect_name)
        with parameter_value("inflow"):
            inflow = simulation_inflow(inflow_spec, aero)
        with parameter_value("insect"):
            self._insect = load_insect(insect_name)
        self._scales = reference_scales(self._insect)
        with parameter_value("insect", TrimError):
            trim = solve_trim(self._insect, inflow=inflow).require()
        # the A the simulated model's identification is compared with (identify's): the paper's
        # Table 3 for paper_derivatives, else the derivatives at the trim of the inflow model
        self._derivative_analysis = analyse_matrix(reference_matrix(self._insect, trim, aero, insect_name),
                                                   self._scales, source="derivatives")
        self._estimator = OnlineEstimator(spw, self._scales.wingbeat_period_nd, method=method, min_events=min_events,
                                          tolerance=tolerance, range_nd=range_nd)
        self._spw = spw
        self._pub_identified = self.create_publisher(StabilityReport, TOPIC_IDENTIFIED, LOCKSTEP_QOS)
        self._pub_derivatives = self.create_publisher(StabilityReport, TOPIC_DERIVATIVE_MODES, LATCHED_QOS)
        self._subs = (LateSubscription(self, BodyState, TOPIC_STATE, self._on_state, LOCKSTEP_QOS),
                      LateSubscription(self, DisturbanceEvent, TOPIC_EVENTS, self._on_event, LOCKSTEP_QOS))
        self._published_derivatives = False
        self.last_estimate = None
        self._last_analysis = None
        #: the step at which the dynamics node reported divergence (None: it did not)
        self.diverged_at: int | None = None
        self.get_logger().info(f"estimator for {self._insect.name} ({method}); derivative-based eigenvalues "
                               f"(U/c): {np.round(self._derivative_analysis.eigenvalues_uc, 5).tolist()}")

    def _on_event(self, msg: DisturbanceEvent) -> None:
        self._estimator.add_event(msg.effective_step)

    def _on_diverged(self, msg: BodyState) -> None:
        """The run diverged: the estimate is not converged, whatever the fit said before (the
        last report says so, with the last identified A)."""
        self.diverged_at = msg.step_index
        self.get_logger().error(f"the dynamics node reported divergence at step {msg.step_index}: "
                                "the identified modes are not converged")
        if self._last_analysis is not None:
            estimate = self.last_estimate
            self._pub_identified.publish(report_msg(self._last_analysis, self._insect.name,
                                                    StabilityReport.SOURCE_IDENTIFIED, estimate.method,
                                                    msg.header.stamp, estimate.fit_quality, False,
                                                    estimate.n_samples))

    def _on_state(self, msg: BodyState) -> None:
        if msg.status == BodyState.STATUS_DIVERGED:
            if self.diverged_at is None:
                self._on_diverged(msg)
            return
        if not self._published_derivatives:
            # canonical CDR (zeroed padding): a report's layout varies, and the middleware would
            # fill its alignment gaps with stale buffer bytes (insect_sim.graph.cdr)
            self._pub_derivatives.publish(serialize_canonical(report_msg(
                self._derivative_analysis, self._insect.name, StabilityReport.SOURCE_DERIVATIVES,
                "derivatives", msg.header.stamp), serialize_message))
            self._published_derivatives = True
        # the deviation from the periodic orbit; the estimator keeps only its identification range
        self._estimator.add_state(msg.step_index, (msg.du_nd, msg.dw_nd, msg.dq_nd, msg.dtheta_rad))
        if msg.step_index % self._spw != 0 or self._estimator.n_events == 0:
            return
        estimate = self._estimator.estimate()
        if estimate is None:
            return
        try:
            analysis = analyse_matrix(estimate.a_matrix_nd, self._scales, source=f"identified ({estimate.method})")
        except ValueError:
            return
        self.last_estimate = estimate
        self._last_analysis = analysis
        converged = estimate.converged and self.diverged_at is None
        self._pub_identified.publish(serialize_canonical(report_msg(
            analysis, self._insect.name, StabilityReport.SOURCE_IDENTIFIED, estimate.method,
            msg.header.stamp, estimate.fit_quality, converged, estimate.n_samples),
            serialize_message))


def main(args=None) -> int:
    return run_nodes(lambda: [EstimatorNode()], args)


if __name__ == "__main__":
    sys.exit(main())
