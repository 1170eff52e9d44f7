"""The flight controller's law from its values (insect_sim.graph.control_parameters), the one
construction of the flight controller, the estimator and `insect-hover launch`'s check:

- it imports no ROS: the module and a build run in a fresh interpreter leave no ROS package in
  ``sys.modules``;
- the law built is the one of the library calls it stands for (the wingbeat plant of the
  graph's simulation, make_law), the same to the bit;
- the launch check (the cycle-average plant) refuses what the build refuses, with the same
  message, and the design cannot tell the plants apart: at every delay and at both ends of
  the weight range both designs are stable (or not) on both plants alike.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from insect_stability.analysis import analyse_insect
from insect_stability.control_law import MAX_DELAY_WINGBEATS, MIN_DELAY_WINGBEATS, ControlLawError, make_law
from insect_sim.dynamics.wingbeat_plant import simulation_plant
from insect_sim.graph.control_parameters import (INPUT_WEIGHT_SCALE_RANGE, ControlLawValues, ControlParameterError,
                                                 build_control_law, check_control_law)
from insect_sim.graph.process import ParameterError
from insect_sim.graph.sim_setup import build_setup

SPW = 32
#: top-level names of the ROS 2 Python packages (test/test_layers.py's list)
ROS = {"rclpy", "rosidl_runtime_py", "rosidl_parser", "rosidl_adapter", "rosgraph_msgs", "builtin_interfaces",
       "std_msgs", "std_srvs", "geometry_msgs", "nav_msgs", "sensor_msgs", "rcl_interfaces", "tf2_msgs",
       "insect_msgs", "ament_index_python", "launch", "launch_ros"}


def test_the_construction_imports_no_ros():
    code = ("import json, sys\n"
            "from insect_sim.graph.control_parameters import ControlLawValues, check_control_law\n"
            "check_control_law(ControlLawValues('hoverfly', 16, design='lqr'))\n"
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(json.loads(out))
    assert "insect_stability" in loaded          # it did run the design
    assert not loaded & ROS, sorted(loaded & ROS)


@pytest.fixture(scope="module")
def hoverfly():
    values = ControlLawValues("hoverfly", SPW)
    system = build_setup("hoverfly", SPW, values.load_mode).system
    return values, analyse_insect("hoverfly", with_paper_check=False), simulation_plant("wingbeat", system,
                                                                                        values.load_mode)


def test_the_law_built_is_the_library_calls_law(hoverfly):
    values, analysis, plant = hoverfly
    built = build_control_law(dataclasses.replace(values, design="lqr", delay_wingbeats=2, dither_deg=0.2,
                                                  dither_seed=7))
    ref = make_law(analysis, "lqr", 2, plant=plant, dither_rad=np.radians(0.2), dither_seed=7)
    assert built.plant == built.law.plant == "wingbeat"
    assert built.law.controller.k_state.tobytes() == ref.controller.k_state.tobytes()
    assert [g.tobytes() for g in built.law.controller.k_inputs] == [g.tobytes() for g in ref.controller.k_inputs]
    assert built.law.eigenvalues_uc.tobytes() == ref.eigenvalues_uc.tobytes()
    assert (built.law.dither_rad, built.law.dither_seed) == (ref.dither_rad, ref.dither_seed)


@pytest.mark.parametrize("change, parameter, reason", [
    ({"design": "pid"}, "design", "'pid' is not one of paper, lqr"),
    ({"delay_wingbeats": 0}, "delay_wingbeats", "must be an integer in 1..8, got 0"),
    ({"delay_wingbeats": 2.0}, "delay_wingbeats", "must be an integer in 1..8, got 2.0"),
    ({"input_weight_scale": 1e7}, "input_weight_scale", "must be in [0.001, 1e+06], got 10000000.0"),
    ({"input_weight_scale": float("nan")}, "input_weight_scale", "must be in [0.001, 1e+06], got nan"),
    ({"input_limit_deg": 25.0}, "input_limit_deg", "the input limit must be > 0 and <= 20 deg, got 25 deg"),
    ({"dither_deg": -0.1}, "dither_deg", "the dither must be >= 0 and <= 2 deg, got -0.1 deg"),
    ({"dither_seed": -1}, "dither_seed", "must be an integer in 0..2147483647, got -1"),
    ({"plant": "exact"}, "plant", "the plant must be one of wingbeat, cycle_average, got 'exact'"),
])
def test_the_launch_check_refuses_what_the_build_refuses(hoverfly, change, parameter, reason):
    values = dataclasses.replace(hoverfly[0], **change)
    for construction in (check_control_law, build_control_law):
        with pytest.raises(ControlParameterError) as caught:
            construction(values)
        assert (caught.value.parameter, caught.value.reason) == (parameter, reason)
        assert str(caught.value) == f"parameter {parameter}: {reason}"


@pytest.mark.parametrize("change, message", [
    ({"load_mode": "bogus"}, "parameter load_mode: 'bogus' is not one of step, midpoint"),
    ({"insect": "nosuchinsect"}, "parameter insect: unknown insect 'nosuchinsect'"),
])
def test_the_simulation_values_are_refused_by_both_as_by_build_setup(hoverfly, change, message):
    values = dataclasses.replace(hoverfly[0], **change)
    for construction in (check_control_law, build_control_law):
        with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
            construction(values)


def test_the_design_is_stable_on_both_plants_alike(hoverfly):
    # the launch check designs on the cycle-average plant instead of the wingbeat plant: it
    # refuses the same settings only if the design's stability does not depend on the plant
    _values, analysis, plant = hoverfly
    outcomes = []
    for design in ("paper", "lqr"):
        for delay in range(MIN_DELAY_WINGBEATS, MAX_DELAY_WINGBEATS + 1):
            for scale in (*INPUT_WEIGHT_SCALE_RANGE, 1.0, 100.0):
                pair = []
                for p in (plant, None):
                    try:
                        make_law(analysis, design, delay, scale, plant=p)
                        pair.append("stable")
                    except ControlLawError as exc:
                        pair.append(str(exc).split(" (")[0])
                outcomes.append((design, delay, scale, *pair))
    assert all(wingbeat == cycle for *_, wingbeat, cycle in outcomes), outcomes
