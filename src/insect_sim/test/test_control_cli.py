"""`insect-hover control` run as a subprocess (python3 -m insect_sim.cli.control): the JSON has
the documented keys, its numbers are those of the library, the tables are printed."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SRC = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(str(SRC / p) for p in ("insect_aero", "insect_stability",
                                                                          "insect_sim")))


def _run(*args, timeout=600):  # a hang guard
    return subprocess.run([sys.executable, "-m", "insect_sim.cli.control", *args], env=ENV,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("design", ["paper", "lqr"])
def test_json_of_one_insect(design):
    proc = _run("--insect", "hoverfly", "--design", design, "--delay-wingbeats", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    r = doc["insects"]["hoverfly"]
    assert doc["failures"] == {}
    assert r["inputs"] == ["dPhi", "dphibar", "dalpha1", "dalpha2"]
    assert np.array(r["B_nd"]).shape == (4, 4) and np.array(r["A_nd"]).shape == (4, 4)
    assert {m["kind"] for m in r["modes_reached"]} == {"unstable_oscillatory", "fast_subsidence", "slow_subsidence"}
    assert len(r["input_sets"]) == 4 + 6 + 1
    assert all(c["agrees"] in (True, False) for c in r["sun_wang_comparison"])
    designs = r["continuous_designs"]
    assert len(designs) == (2 if design == "paper" else 1)
    for d in designs:
        assert d["closed_loop"]["stable"] is True
        assert d["delay_margin_wingbeats"] > 0
        assert {lm["loop"] for lm in d["loops"]} <= set(d["inputs"])
        # the closed-loop matrix is A - B K with the printed gains
        b = np.array(r["B_nd"])[:, [r["inputs"].index(n) for n in d["inputs"]]]
        acl = np.array(r["A_nd"]) - b @ np.array(d["gain"])
        assert np.array(d["closed_loop"]["system_matrix_nd"]) == pytest.approx(acl, rel=1e-12, abs=1e-15)
    s = r["sampled_design"]
    assert s["delay_wingbeats"] == 2 and s["stable"] is True and 2 in s["tolerated_delays_wingbeats"]
    # the default plant (wingbeat) remembers D + 1 inputs: its transition also feels u_{k-D-1}
    assert s["plant"] == "wingbeat" and len(s["gain_past_inputs"]) == 3
    assert max(abs(complex(*z)) for z in s["eigenvalues_per_wingbeat"]) == pytest.approx(s["spectral_radius"])


def test_human_output_has_the_sections():
    proc = _run("--insect", "dronefly")
    assert proc.returncode == 0, proc.stderr
    for title in ("Input matrix B", "PBH test per mode", "Controllability per input set",
                  "Sun & Wang (2007) conclusions", "Design paper (dphibar, dPhi): margins per loop",
                  "Design paper (dalpha2, dalpha1): closed-loop modes", "Sampled loop as the node runs it",
                  "run with an actual delay"):
        assert title in proc.stdout, title


def test_cycle_average_plant_remembers_d_inputs_and_differs_from_the_wingbeat_plant():
    docs = {plant: json.loads(_run("--insect", "hoverfly", "--design", "lqr", "--plant", plant, "--json").stdout)
            for plant in ("cycle_average", "wingbeat")}
    ca, wb = (docs[p]["insects"]["hoverfly"]["sampled_design"] for p in ("cycle_average", "wingbeat"))
    assert ca["plant"] == "cycle_average" and len(ca["gain_past_inputs"]) == 1
    assert wb["plant"] == "wingbeat" and len(wb["gain_past_inputs"]) == 2
    assert ca["stable"] and wb["stable"] and ca["gain_state"] != wb["gain_state"]
