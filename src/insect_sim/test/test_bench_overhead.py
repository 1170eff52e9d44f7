"""The arithmetic of `bench recorder`'s lock-step overhead: runs alternate without and with the
recorder, the figure is the ratio of the medians, and each pair's ratio shows the scatter."""
import pytest

from insect_sim.bench.recorder import OverheadResult, measure_lockstep_overhead


def test_runs_alternate_and_each_pair_is_reported(tmp_path):
    calls = []
    lockstep_s = iter([1.0, 1.5, 2.0, 2.2, 1.0, 1.05])    # without, with, without, with, ...

    def run_graph(record_path):
        calls.append(record_path)
        return next(lockstep_s)

    result = measure_lockstep_overhead(run_graph, repeat=3, directory=tmp_path)
    assert [path is None for path in calls] == [True, False] * 3
    assert len({path for path in calls if path}) == 3          # a new file for every recorded run
    assert result.pair_fractions == pytest.approx([0.5, 0.1, 0.05], rel=1e-12)
    assert result.overhead_fraction == pytest.approx(1.5 / 1.0 - 1.0, rel=1e-12)   # medians 1.5 / 1.0


def test_without_lockstep_times_the_wall_times_are_used():
    result = OverheadResult(baseline_s=[2.0, 4.0], recorded_s=[3.0, 4.4])
    assert result.pair_fractions == pytest.approx([0.5, 0.1], rel=1e-12)
    assert result.overhead_fraction == pytest.approx(result.wall_overhead_fraction, rel=1e-12)
