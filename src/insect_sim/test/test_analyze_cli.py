"""`insect-hover analyze` run as a subprocess (python3 -m insect_sim.cli.analyze)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(str(SRC / p) for p in ("insect_aero", "insect_stability",
                                                                          "insect_sim")))
HOVERFLY_YAML = SRC / "insect_aero" / "insect_aero" / "data" / "insects" / "hoverfly.yaml"


def _run(*args, timeout=600):  # a hang guard
    return subprocess.run([sys.executable, "-m", "insect_sim.cli.analyze", *args], env=ENV,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def all_json():
    proc = _run("--insect", "all", "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)       # exactly one JSON object on stdout


def test_json_has_the_documented_keys(all_json):
    insects = all_json["insects"]
    assert set(insects) == {"hoverfly", "dronefly", "cranefly", "hawkmoth", "bumblebee"}
    for name, r in insects.items():
        assert set(r["trim"]) >= {"alpha_d_deg", "alpha_u_deg", "mean_stroke_angle_deg", "residuals", "success"}
        assert set(r["trim"]["residuals"]) == {"lift", "horizontal", "moment"}
        assert r["trim"]["success"] is True
        assert set(r["derivatives_nd"]) == {"Xu", "Zu", "Mu", "Xw", "Zw", "Mw", "Xq", "Zq", "Mq"}
        assert len(r["system_matrix_nd"]) == 4 and all(len(row) == 4 for row in r["system_matrix_nd"])
        for key in ("eigenvalues_Uc", "eigenvalues_n", "eigenvalues_per_s"):
            assert len(r[key]) == 4 and all(len(z) == 2 for z in r[key])
        assert [m["kind"] for m in r["modes"]][0] in ("unstable_oscillatory", "stable_oscillatory")
        for m in r["modes"]:
            assert set(m) >= {"kind", "eigenvalue_Uc", "period_s", "time_to_double_or_half_s", "doubles",
                              "eigenvector"}
            assert len(m["eigenvector"]["magnitude"]) == 4 and len(m["eigenvector"]["phase_deg"]) == 4
        assert "lambda4_eq31_Uc" in r["approximate_eigenvalues_Uc"]
        assert r["control_inputs"] == ["dPhi", "dphibar", "dalpha1", "dalpha2"]
        assert set(r["control_derivatives_nd"]) == set(r["control_inputs"])
        assert all(set(v) == {"X", "Z", "M"} for v in r["control_derivatives_nd"].values())
        for key in ("B_nd", "B_si"):
            assert len(r[key]) == 4 and all(len(row) == 4 for row in r[key]) and r[key][3] == [0.0] * 4
        # B's force rows are the control derivatives over m+, the moment row over I+ (Eq. 28)
        scales = r["reference_scales"]
        for j, control in enumerate(r["control_inputs"]):
            d = r["control_derivatives_nd"][control]
            assert r["B_nd"][0][j] == pytest.approx(d["X"] / scales["mass_nd"], rel=1e-12)
            assert r["B_nd"][2][j] == pytest.approx(d["M"] / scales["inertia_nd"], rel=1e-12)
        assert r["largest_eigenvalue_over_n"] > 0
        assert "paper" in r and "table4" in r["paper"]
        if name == "bumblebee":
            assert "from_paper_derivatives" not in r and "table3" not in r["paper"]
        else:
            fp = r["from_paper_derivatives"]
            assert fp["n_checks"] == 31 and "checks" in fp and "eigenvalues_Uc" in fp
    cf = insects["cranefly"]["from_paper_derivatives"]
    assert cf["misprint_flagged"] is True
    assert cf["gross_inconsistencies"] == ["table4.mode1_real_n"]
    assert insects["hoverfly"]["from_paper_derivatives"]["inconsistencies"] == []


def test_human_output_has_the_tables():
    proc = _run("--insect", "cranefly")
    assert proc.returncode == 0, proc.stderr
    for title in ("Table 2", "Table 3", "Table 4", "Table 5", "Table 7", "§3.3.1", "known misprint"):
        assert title in proc.stdout


def test_unknown_insect_exits_2_naming_it():
    proc = _run("--insect", "nosuch")
    assert proc.returncode == 2
    assert "nosuch" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stdout == ""


def test_negative_mass_yaml_exits_2_naming_the_field(tmp_path):
    text = HOVERFLY_YAML.read_text()
    assert "mass_mg: 27.3" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("mass_mg: 27.3", "mass_mg: -27.3"))
    proc = _run("--insect", str(bad), "--json")
    assert proc.returncode == 2
    assert "mass_mg" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stdout == ""


def test_trim_failure_is_reported_with_exit_1(tmp_path):
    # 5.5 times the hoverfly's mass (a plausible body density): beyond what its wings can lift.
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(HOVERFLY_YAML.read_text().replace("mass_mg: 27.3", "mass_mg: 150"))
    proc = _run("--insect", str(heavy), "--json")
    assert proc.returncode == 1, proc.stderr
    r = json.loads(proc.stdout)["insects"]["hoverfly"]
    assert r["ok"] is False and r["trim"]["success"] is False
    assert "no hovering trim" in r["error"] and "modes" not in r


def test_dispatcher_has_the_analyze_entry():
    """`insect-hover analyze` dispatches to insect_sim.cli.analyze: a missing entry fails."""
    proc = subprocess.run([sys.executable, "-m", "insect_sim.cli.main", "analyze", "--insect", "nosuch"], env=ENV,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and "nosuch" in proc.stderr, proc.stderr
    assert "invalid choice" not in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, "-m", "insect_sim.cli.main", "analyze", "--insect", "hoverfly", "--json"],
                          env=ENV, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert set(json.loads(proc.stdout)["insects"]) == {"hoverfly"}


def test_inflow_models_side_by_side_in_json():
    proc = _run("--insect", "hoverfly", "--inflow", "none,uniform", "--json")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)["insects"]["hoverfly"]
    models = r["inflow"]["models"]
    assert list(models) == ["none", "uniform"] and r["inflow"]["model"] == "none"
    none, uniform = models["none"], models["uniform"]
    # the first model fills the top-level keys, as without --inflow
    assert none["derivatives_nd"] == r["derivatives_nd"] and none["modes"] == r["modes"]
    assert none["induced_velocity_m_s"] == 0.0
    assert uniform["model"] == "uniform" and uniform["induced_power_factor"] == 1.0
    assert uniform["induced_velocity_U"] == uniform["induced_velocity_m_s"] / r["reference_scales"]["velocity_m_s"]
    assert 0.8 < uniform["induced_velocity_m_s"] < 1.0          # sqrt(mg / (2 rho Phi R^2)) ~ 0.9 m/s
    assert set(uniform["derivative_breakdown_nd"]) == {"translational", "rotational", "added_mass",
                                                       "frozen_inflow", "inflow_response"}
    assert set(uniform["series_solver"]) == {"u", "w", "q"}
    assert set(uniform["relative_gap_to_paper"]) == {"mode1_real", "mode1_imag", "mode2", "mode3", "Zw"}
    for key in ("trim", "derivatives_nd", "system_matrix_nd", "modes", "approximate_eigenvalues_Uc"):
        assert key in uniform


@pytest.mark.parametrize("spec, word", [("none,sideways", "sideways"), ("local:1:1", "n_sectors"),
                                        ("local:1:abc", "'abc'"), ("local:0.1", "induced_power_factor"),
                                        ("uniform:1:16", "sector")])
def test_bad_inflow_exits_2_naming_it(spec, word):
    proc = _run("--insect", "hoverfly", "--inflow", spec)
    assert proc.returncode == 2
    assert word in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stdout == ""
