"""Offline analysis of a recorded run (pure: records in, results out; no rclpy, no mcap).

``insect-hover analyze-bag`` reads the MCAP file in :mod:`insect_sim.cli.analyze_bag` and hands
the decoded streams to :func:`analyse_bag` as plain arrays (:class:`BagStreams`).

- :mod:`.records`: the input records (streams of one bag) and the results, the verdicts;
- :mod:`.replay`: the estimator replayed on the bag, the live-vs-offline comparison;
- :mod:`.segments`: the disturbance responses and the linear-model predictions;
- :mod:`.pipeline`: :func:`analyse_bag` and its steps;
- :mod:`.to_json` and :mod:`.render_text`: the outputs.
"""

from insect_stability.offline.pipeline import analyse_bag
from insect_stability.offline.records import (AGREEMENT_TOLERANCE, VERDICT_DIFFERENT, VERDICT_IDENTICAL,
                                              VERDICT_WITHIN_ROUNDING, BagAnalysis, BagAnalysisError, BagStreams,
                                              EventRecord, LiveComparison, Prediction, ReportRecord, Segment,
                                              StateStream, paper_table4_eigenvalues)
from insect_stability.offline.render_text import live_summary, render_text
from insect_stability.offline.replay import live_comparison, replay_estimates
from insect_stability.offline.to_json import to_json_dict

__all__ = ["AGREEMENT_TOLERANCE", "VERDICT_DIFFERENT", "VERDICT_IDENTICAL", "VERDICT_WITHIN_ROUNDING", "BagAnalysis",
           "BagAnalysisError", "BagStreams", "EventRecord", "LiveComparison", "Prediction", "ReportRecord", "Segment",
           "StateStream", "analyse_bag", "live_comparison", "live_summary", "paper_table4_eigenvalues",
           "render_text", "replay_estimates", "to_json_dict"]
