"""The online closed-loop identification (insect_stability.closed_loop_identification.OnlineClosedLoop,
what the estimator node runs with a flight controller) on an in-process closed-loop run.

Fed in the bus's order (a disturbance event before its step's state, the controls of a wingbeat
before its state), every estimate is the offline ``identify_closed_loop`` of the same prefix
exactly (the same function on the same arrays); it converges, and with the law's dither it gives
the plant's A. The node on the real bus: test/test_estimator_closed_loop.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from insect_stability.analysis import analyse_insect
from insect_stability.closed_loop_identification import OnlineClosedLoop, identify_closed_loop
from insect_stability.control_law import make_law
from insect_stability.identification import match_eigenvalues
from insect_sim.dynamics.closed_loop import every_n_wingbeats, run_closed_loop
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.graph.sim_setup import build_setup

SPW = 32
WINGBEATS = 250


@pytest.fixture(scope="module")
def dithered_run():
    law = make_law(analyse_insect("hoverfly", with_paper_check=False), "paper", dither_rad=math.radians(0.2),
                   dither_seed=3)
    system = build_setup("hoverfly", SPW, "midpoint").system
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    due = every_n_wingbeats(system, WINGBEATS, 0.005, 50, 5)
    run = run_closed_loop(system, orbit, law, WINGBEATS * SPW, "midpoint", due)
    assert run.diverged_at_step is None
    return law, orbit, due, run


def test_online_estimates_are_the_offline_identification_of_the_same_prefix(dithered_run):
    law, orbit, due, run = dithered_run
    x, u = run.stroboscopic(SPW), run.controls()
    online = OnlineClosedLoop(law, SPW)
    for out in run.outputs[:law.delay_wingbeats]:                 # the zero controls come first
        online.add_control(out.wingbeat_index, out.control.as_array())
    estimates = {}
    for w in range(WINGBEATS + 1):
        for step in sorted(k for k in due if k <= w * SPW and k > (w - 1) * SPW):
            online.add_event(step)
        if w + law.delay_wingbeats < len(u):
            online.add_control(w + law.delay_wingbeats, u[w + law.delay_wingbeats])
        online.add_state(w * SPW, x[w])
        online.add_state(w * SPW + 1, x[w] + 1.0)                 # not a wingbeat's first step: ignored
        assert online.ready(w)
        if (e := online.estimate(w)) is not None:
            estimates[w] = e
    starts = sorted(k // SPW for k in due)
    # nothing before the first disturbance; then an estimate every wingbeat once the fit is determined
    assert min(estimates) > starts[0] and max(estimates) == WINGBEATS
    for w in (min(estimates), 120, WINGBEATS):
        offline = identify_closed_loop(x[:w + 1], u[:w + 1], law, skip=[j - 1 for j in starts if j - 1 < w])
        got = estimates[w].identification
        np.testing.assert_array_equal(got.closed_eigenvalues_uc, offline.closed_eigenvalues_uc)
        np.testing.assert_array_equal(got.closed_matrix, offline.closed_matrix)
        np.testing.assert_array_equal(got.a_open_nd, offline.a_open_nd)
        assert estimates[w].n_events == sum(1 for j in starts if j - 1 < w)
    final = estimates[WINGBEATS]
    assert final.converged and not estimates[min(estimates)].converged
    # the dither makes the plant identifiable: A against the orbit's Floquet exponents (docs/control.md
    # §7 measured 0.4-3 % at 400 wingbeats; bound with margin for 250)
    floquet = np.log(orbit.floquet_multipliers.astype(complex)) / law.period_nd
    _, rel = match_eigenvalues(floquet, final.identification.open_eigenvalues_uc)
    assert np.all(rel < 0.08), rel
    assert np.all(final.identification.relative_difference < 0.10)


def test_online_estimate_waits_for_missing_data(dithered_run):
    law, _, due, run = dithered_run
    x, u = run.stroboscopic(SPW), run.controls()
    online = OnlineClosedLoop(law, SPW)
    for step in due:
        online.add_event(step)
    for w in range(120):
        online.add_state(w * SPW, x[w])
        if w != 60:
            online.add_control(w, u[w])
    assert online.ready(59) and not online.ready(60) and online.estimate(100) is None
    online.add_control(60, u[60])
    assert online.ready(119) and online.estimate(119) is not None
