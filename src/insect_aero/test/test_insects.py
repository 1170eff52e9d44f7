"""Insect parameter files: Table 1 round trip and validation of bad files."""

import json
import math
from pathlib import Path

import pytest
import yaml

from insect_aero.insects import (BUILTIN_INSECTS, InsectParameterError, builtin_insect_path,
                                 load_insect)

PAPER = json.loads((Path(__file__).parents[2] / "insect_stability" / "insect_stability" / "data"
                    / "paper_tables.json").read_text())


@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_table1_values_are_loaded_in_si(name):
    row = dict(zip(PAPER["table1_morphology_kinematics"]["columns"],
                   PAPER["table1_morphology_kinematics"]["rows"][name]))
    ins = load_insect(name)
    assert ins.mass_kg == pytest.approx(row["m_mg"] * 1e-6, rel=1e-12)
    assert ins.wing_length_m == pytest.approx(row["R_mm"] * 1e-3, rel=1e-12)
    assert ins.mean_chord_m == pytest.approx(row["c_mm"] * 1e-3, rel=1e-12)
    assert ins.hinge_to_cg_m == pytest.approx(row["l1_over_lb"] * row["lb_over_R"] * row["R_mm"] * 1e-3, rel=1e-12)
    assert ins.pitch_inertia_kg_m2 == pytest.approx(row["Iy_kg_m2"], rel=1e-12)
    assert ins.stroke_amplitude_rad == pytest.approx(math.radians(row["Phi_deg"]), rel=1e-12)
    assert ins.wingbeat_frequency_hz == pytest.approx(row["n_Hz"], rel=1e-12)
    assert ins.body_angle_rad == pytest.approx(math.radians(row["chi_deg"]), rel=1e-12)
    assert ins.free_body_angle_rad == pytest.approx(math.radians(row["chi0_deg"]), rel=1e-12)
    assert ins.stroke_plane_angle_rad == pytest.approx(math.radians(row["beta_deg"]), abs=1e-15)
    # every number not in Table 1 names its source
    assert all(src.strip() for src in ins.sources.values())


def _bad_file(tmp_path, mutate):
    data = yaml.safe_load(builtin_insect_path("hoverfly").read_text())
    mutate(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("mutate, fragment", [
    (lambda d: d["table1"].pop("mass_mg"), "table1.mass_mg: missing"),
    (lambda d: d["table1"].__setitem__("mass_mg", -1.0), "table1.mass_mg: -1 is outside the plausible range"),
    (lambda d: d["table1"].__setitem__("wingbeat_frequency_hz", 0), "wingbeat_frequency_hz: 0 is outside the plausible range"),
    (lambda d: d["table1"].__setitem__("r2_over_R", 1.5), "r2_over_R"),
    (lambda d: d["table1"].__setitem__("stroke_amplitude_deg", "wide"), "stroke_amplitude_deg: expected a number"),
    (lambda d: d["table1"].__setitem__("pitch_inertia_kg_m2", float("nan")), "must be finite"),
    (lambda d: d["table1"].__setitem__("wing_span_mm", 3.0), "unknown field"),
    (lambda d: d["model"]["flip_fraction"].__setitem__("value", 0.7), "model.flip_fraction"),
    (lambda d: d["model"]["wing_mass_fraction"].pop("source"), "needs a 'source'"),
    (lambda d: d.pop("model"), "missing section 'model'"),
])
def test_bad_files_are_refused_naming_the_field(tmp_path, mutate, fragment):
    path = _bad_file(tmp_path, mutate)
    with pytest.raises(InsectParameterError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        load_insect(path)


def test_unknown_name_and_malformed_yaml(tmp_path):
    with pytest.raises(InsectParameterError, match="unknown insect 'mayfly'"):
        load_insect("mayfly")
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\ntable1: [1, 2\n")
    with pytest.raises(InsectParameterError, match="not valid YAML"):
        load_insect(path)
    with pytest.raises(InsectParameterError, match="absent.yaml: no such file"):
        load_insect(tmp_path / "absent.yaml")


def test_yaml_1_2_floats_are_numbers(tmp_path):
    """``1.84e-10`` is a float in YAML 1.1 too; ``2e-10`` only in YAML 1.2 (PyYAML reads a
    string): both load as the same number."""
    text = builtin_insect_path("hoverfly").read_text()
    path = tmp_path / "exp.yaml"
    path.write_text(text.replace("pitch_inertia_kg_m2: 1.84e-10", "pitch_inertia_kg_m2: 184e-12"))
    assert load_insect(path).pitch_inertia_kg_m2 == load_insect("hoverfly").pitch_inertia_kg_m2


def test_every_range_has_a_source_and_holds_the_builtin_insects():
    from insect_aero.insects import MODEL_RANGES, TABLE1_RANGES
    for bounds in (*TABLE1_RANGES.values(), *MODEL_RANGES.values()):
        assert bounds.low < bounds.high and bounds.source.strip()
    for name in BUILTIN_INSECTS:
        load_insect(name)       # every built-in insect lies inside every range


def test_user_file_with_the_schema_loads(tmp_path):
    data = yaml.safe_load(builtin_insect_path("hoverfly").read_text())
    data["name"] = "my_fly"
    data["table1"]["mass_mg"] = 30.0
    path = tmp_path / "my_fly.yaml"
    path.write_text(yaml.safe_dump(data))
    ins = load_insect(path)
    assert ins.name == "my_fly" and ins.mass_kg == pytest.approx(30e-6)
