"""The disturbance limits hold in total (pure library: insect_sim.dynamics.disturbance_requests), and the
request names are one list, used by the .srv comment and docs/interfaces.md."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from insect_sim.dynamics.disturbance_requests import (REQUEST_FIELDS, SCHEDULE_HORIZON_STEPS, DisturbanceLimits,
                                             DisturbanceError, check_at_step, check_schedule,
                                             parse_request)
from insect_sim.graph.sim_setup import build_setup

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def system():
    return build_setup("hoverfly", 32, "midpoint").system


def _accept_all(system, requests, at_step=100, deviation=(0.0, 0.0, 0.0, 0.0)):
    """Schedule each (names, values) at at_step as the node does; the number accepted."""
    schedule, accepted, messages = {}, 0, set()
    for names, values in requests:
        try:
            req = parse_request(names, values, DisturbanceLimits(), system, at_step * system.dt_s)
            check_schedule(schedule, at_step, req, deviation, DisturbanceLimits())
        except DisturbanceError as exc:
            messages.add(str(exc).split(" exceeds")[0])
            continue
        schedule.setdefault(at_step, []).append(req)
        accepted += 1
    return accepted, messages


def test_forty_full_size_steps_for_one_step_are_refused_but_the_first(system):
    accepted, messages = _accept_all(system, [(["du_nd"], [0.05])] * 40)
    assert accepted == 1
    assert messages == {"velocity change |du| = 0.1 (sum of the 2 requests due at step 100)"}


def test_opposite_steps_cancel_and_a_reset_starts_the_sum_again(system):
    accepted, _ = _accept_all(system, [(["du_nd"], [0.05]), (["du_nd"], [-0.05]), (["du_nd"], [0.05])])
    assert accepted == 3
    accepted, _ = _accept_all(system, [(["du_nd"], [0.05]), (["reset_to_trim", "du_nd"], [1, 0.05])])
    assert accepted == 2


def test_the_resulting_deviation_is_limited_too(system):
    # already 0.09 off the orbit: a further 0.02 would leave the linear range (0.1), a reset would not
    accepted, messages = _accept_all(system, [(["du_nd"], [0.02])], deviation=(0.09, 0, 0, 0))
    assert accepted == 0 and any("deviation from the orbit at step 100" in m for m in messages)
    accepted, _ = _accept_all(system, [(["reset_to_trim", "du_nd"], [1, 0.02])], deviation=(0.09, 0, 0, 0))
    assert accepted == 1
    # a full-size step from a state a rounding error off the orbit is accepted
    accepted, _ = _accept_all(system, [(["du_nd"], [0.05])], deviation=(1e-12, 0, 0, 0))
    assert accepted == 1
    # changes at earlier steps add up in the deviation at later ones
    schedule = {}
    for step in (10, 20, 30):
        req = parse_request(["dw_nd"], [0.05], DisturbanceLimits(), system, step * system.dt_s)
        if step == 30:
            with pytest.raises(DisturbanceError, match="deviation from the orbit at step 30"):
                check_schedule(schedule, step, req, np.zeros(4), DisturbanceLimits())
        else:
            check_schedule(schedule, step, req, np.zeros(4), DisturbanceLimits())
            schedule[step] = [req]


def test_at_step_is_bounded():
    with pytest.raises(DisturbanceError, match="after the end of the run"):
        check_at_step(2**64 - 1, 5, 1000)
    with pytest.raises(DisturbanceError, match=f"more than {SCHEDULE_HORIZON_STEPS} steps ahead"):
        check_at_step(2**64 - 1, 5, 0)
    with pytest.raises(DisturbanceError, match="not in the future"):
        check_at_step(4, 5, 0)
    check_at_step(1000, 5, 1000)
    check_at_step(5 + SCHEDULE_HORIZON_STEPS, 5, 0)


def test_one_list_of_request_names(system):
    with pytest.raises(DisturbanceError) as info:
        parse_request(["wind"], [0.01], DisturbanceLimits(), system, 0.0)
    assert info.value.args[0].endswith("accepted: " + ", ".join(REQUEST_FIELDS))
    srv = (REPO / "src/insect_msgs/srv/InjectDisturbance.srv").read_text()
    listed = re.search(r"Accepted names: ([^.]*)\.", srv.replace("\n# ", " ")).group(1)
    assert [n.strip() for n in listed.split(",")] == list(REQUEST_FIELDS)
    docs = (REPO / "docs/interfaces.md").read_text()
    in_docs = re.search(r"names from ([^)]*)\)", docs.replace("\n", " ")).group(1)
    assert re.findall(r"`(\w+)`", in_docs) == list(REQUEST_FIELDS)
