"""What one sweep task computes on a worker: the hover analysis of a grid point
(:func:`insect_stability.sweep.analyse_point`) and, when asked, the wingbeat-resolved
identification of A and the rigid-body difference (:mod:`insect_sim.dynamics.rigid_body_check`).

Pure library calls: no ROS, no scheduler, no files (test/test_layers.py keeps rclpy out of this
package, so a worker never starts or joins a ROS graph). The functions take and return plain
picklable values; a point that fails raises :class:`insect_stability.sweep.SweepPointError`
with its key and the reason.
"""

from __future__ import annotations

import os
import time

import numpy as np

from insect_stability.sweep import (BaseInsect, SweepPoint, SweepPointError, analyse_point,
                                    insect_at, load_base)
from insect_stability.trim import TrimError

#: identification columns of the results table: the largest relative difference between the
#: eigenvalues of A identified from the wingbeat-resolved responses and those of A from the
#: cycle-averaged derivatives, per method (rigid_body_check.RigidBodyTest.comparison), and the
#: length of each response. ``rigid_body_difference`` is the stroboscopic one.
IDENTIFY_COLUMNS = ("rigid_body_difference", "rb_diff_stroboscopic", "rb_diff_equation_error",
                    "rb_diff_floquet_jacobian", "identification_wingbeats")
_METHOD_COLUMNS = {"stroboscopic": "rb_diff_stroboscopic",
                   "equation-error": "rb_diff_equation_error",
                   "floquet-jacobian": "rb_diff_floquet_jacobian"}


def _pairs(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def identification(point: SweepPoint, base: BaseInsect) -> tuple[dict, dict]:
    """The rigid-body test of one point: (its columns of the row, the detail for the JSON)."""
    from insect_sim.dynamics.rigid_body_check import rigid_body_test
    try:
        test = rigid_body_test(insect_at(base, point))
    except (TrimError, ValueError, RuntimeError, np.linalg.LinAlgError) as error:
        raise SweepPointError.at(point, f"identification failed: {error}") from None
    comparison = test.comparison()
    columns = {column: float(comparison[method]["max_relative_difference"])
               for method, column in _METHOD_COLUMNS.items()}
    columns["rigid_body_difference"] = columns["rb_diff_stroboscopic"]
    columns["identification_wingbeats"] = float(test.wingbeats)
    detail = {method: {"eigenvalues_n": _pairs(c["eigenvalues_n"]),
                       "relative_difference": [float(x) for x in c["relative_difference"]],
                       "max_relative_difference": float(c["max_relative_difference"])}
              for method, c in comparison.items()}
    detail["response_status"] = list(test.statuses)
    return columns, detail


def run_point(point: SweepPoint, base: BaseInsect, identify: bool = False) -> dict:
    """One task: ``{"row": flat row, "eigen": modes, "identification": detail or None,
    "compute_s": wall time on the worker, "cpu_s": its CPU time, "pid": the worker's process}``."""
    t0, cpu0 = time.perf_counter(), time.process_time()
    row, eigen = analyse_point(base, point)
    detail = None
    if identify:
        columns, detail = identification(point, base)
        row.update(columns)
    return {"row": row, "eigen": eigen, "identification": detail,
            "compute_s": time.perf_counter() - t0, "cpu_s": time.process_time() - cpu0,
            "pid": os.getpid()}


def reference_point(name: str) -> SweepPoint:
    """The grid point of a built-in insect as its file stands (key ``ref-<name>``)."""
    return SweepPoint(-1, f"ref-{name}", ())


def run_reference(name: str) -> dict:
    """A built-in insect with the identification: the reference points of the rigid-body plot."""
    result = run_point(reference_point(name), load_base(name), identify=True)
    result["row"]["insect"] = name
    return result
