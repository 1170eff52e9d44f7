"""`insect-hover sweep`: the grid and the point (pure), the result files, and real sweeps on a
dask.distributed LocalCluster (worker processes), read back and checked against the same points
analysed in this process."""
import math
import subprocess
import sys
from pathlib import Path

import pytest

from insect_stability.sweep import (ISOMETRIC_SCALE, SweepError, SweepPoint, SweepPointError,
                                    analyse_point, insect_at, load_base, make_grid, parse_vary,
                                    point_mapping, result_columns, variable_fields)
from insect_sim.sweep.results import read_json, read_table, write_table
from insect_sim.sweep.task import IDENTIFY_COLUMNS, identification

VENV_BIN = Path(sys.executable).parent
#: the one failing point of the cluster sweeps: a stroke amplitude no wing can sweep
FAILING = "stroke_amplitude_deg=190"


@pytest.fixture(scope="module")
def hoverfly():
    return load_base("hoverfly")


def _vary(hoverfly, text):
    return parse_vary(text, variable_fields(hoverfly))


# ------------------------------------------------------------------ grid and point (pure)

def test_values_run_from_lo_to_hi_inclusive(hoverfly):
    v = _vary(hoverfly, "wingbeat_frequency_hz=140:180:5")
    assert v.values == (140.0, 150.0, 160.0, 170.0, 180.0)
    assert _vary(hoverfly, "stroke_amplitude_deg=0.1:0.7:7").values[-1] == 0.7   # HI exactly
    assert _vary(hoverfly, "mass_mg=20:20:1").values == (20.0,)


def test_grid_is_the_product_with_the_first_field_slowest(hoverfly):
    grid = make_grid([_vary(hoverfly, "wingbeat_frequency_hz=140:160:2"),
                      _vary(hoverfly, "wing_mass_fraction=0.001:0.003:3")])
    assert [p.key for p in grid] == [f"p{k:03d}" for k in range(6)]
    assert [dict(p.values)["wingbeat_frequency_hz"] for p in grid] == [140.0] * 3 + [160.0] * 3
    assert [dict(p.values)["wing_mass_fraction"] for p in grid] == [0.001, 0.002, 0.003] * 2


def test_a_point_is_the_file_with_its_fields_set_and_validated_as_a_file(hoverfly):
    point = SweepPoint(0, "p000", (("wingbeat_frequency_hz", 150.0), ("wing_mass_fraction", 0.003)))
    insect = insect_at(hoverfly, point)
    assert insect.wingbeat_frequency_hz == 150.0
    assert insect.wing_mass_kg == 0.003 * hoverfly.params.mass_kg
    assert insect.stroke_amplitude_rad == hoverfly.params.stroke_amplitude_rad
    assert hoverfly.mapping["table1"]["wingbeat_frequency_hz"] == 160    # the base is a copy
    with pytest.raises(SweepPointError, match=r"^p007 \(stroke_amplitude_deg=190\): .*"
                                              r"table1\.stroke_amplitude_deg: .*outside"):
        analyse_point(hoverfly, SweepPoint(7, "p007", (("stroke_amplitude_deg", 190.0),)))


def test_isometric_scale_scales_lengths_mass_and_inertia(hoverfly):
    s = 1.5
    data = point_mapping(hoverfly.mapping, ((ISOMETRIC_SCALE, s),))
    t1, base = data["table1"], hoverfly.mapping["table1"]
    assert data["table1"]["wing_length_mm"] == base["wing_length_mm"] * s
    assert t1["mean_chord_mm"] == base["mean_chord_mm"] * s
    assert t1["mass_mg"] == base["mass_mg"] * s ** 3
    assert t1["pitch_inertia_kg_m2"] == base["pitch_inertia_kg_m2"] * s ** 5
    assert t1["wingbeat_frequency_hz"] == base["wingbeat_frequency_hz"]
    # a field given with the scale overrides the scaled value
    data = point_mapping(hoverfly.mapping, ((ISOMETRIC_SCALE, s), ("mass_mg", 30.0)))
    assert data["table1"]["mass_mg"] == 30.0


def test_trim_failure_is_a_point_failure_with_the_solver_reason(hoverfly):
    # the hoverfly at 140 Hz and 80 deg cannot carry its weight (the map of docs/sweeps.md)
    point = SweepPoint(0, "p000", (("wingbeat_frequency_hz", 140.0), ("stroke_amplitude_deg", 80.0)))
    with pytest.raises(SweepPointError, match=r"^p000 \(.*\): no hovering trim for hoverfly") as info:
        analyse_point(hoverfly, point)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("text, reason", [
    ("wingbeat_frequency_hz", "expected FIELD=LO:HI:N"),
    ("=1:2:3", "expected FIELD=LO:HI:N"),
    ("wingspan=1:2:3", "unknown field 'wingspan'"),
    ("mass_mg=1:2", "expected LO:HI:N"),
    ("mass_mg=a:2:3", "LO 'a' is not a number"),
    ("mass_mg=1:nan:3", "HI must be finite"),
    ("mass_mg=1:2:0", "N must be at least 1"),
    ("mass_mg=1:2:2.5", "N '2.5' is not a whole number"),
    ("mass_mg=3:2:2", "LO 3 is above HI 2"),
    ("mass_mg=2:2:3", "LO equals HI, so N must be 1"),
])
def test_bad_vary_text_is_refused_with_the_reason(hoverfly, text, reason):
    with pytest.raises(SweepError, match=f"--vary '{text}': .*{reason}"):
        _vary(hoverfly, text)


def test_table_round_trip_is_exact(tmp_path):
    rows = [{"key": "p000", "index": 0, "ok": True, "error": None, "x": 0.1 + 0.2,
             "mode4_kind": None, "stable": False, "y": -1.2345678901234567e-17},
            {"key": "p001", "index": 1, "ok": False, "error": 'a, "quoted" reason', "x": None}]
    columns = ["key", "index", "ok", "error", "x", "mode4_kind", "stable", "y"]
    back = read_table(write_table(tmp_path / "t.csv", rows, columns))
    assert back == [{c: r.get(c) for c in columns} for r in rows]


# ------------------------------------------------------------------ real sweeps on Dask

def _sweep(*args, timeout=600):  # a hang guard
    return subprocess.run([str(VENV_BIN / "insect-hover"), "sweep", *args], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def _same(got, expected, column):
    """Same machine, same run: exact, or within 1e-12 relative where a worker's BLAS threads
    may reorder a sum."""
    if isinstance(expected, float) and isinstance(got, float):
        assert math.isclose(got, expected, rel_tol=1e-12, abs_tol=1e-300), (column, got, expected)
    else:
        assert got == expected, (column, got, expected)


def test_sweep_with_identification_on_a_local_cluster(tmp_path, hoverfly):
    """Two worker processes, three points of which one fails (its reason reported, the others
    done), the five built-in insects as references; the files read back equal the same points
    analysed here."""
    out = tmp_path / "sweep"
    proc = _sweep("--insect", "hoverfly", "--vary", "stroke_amplitude_deg=90:190:3", "--identify",
                  "--workers", "2", "--out", str(out))
    assert proc.returncode == 1, proc.stderr          # 1: a point failed, the rest done
    assert "Traceback" not in proc.stderr
    failures = [line for line in proc.stderr.splitlines() if "point failed" in line]
    assert len(failures) == 1, proc.stderr
    assert "p002 (stroke_amplitude_deg=190): " in failures[0]
    assert "table1.stroke_amplitude_deg" in failures[0] and "outside" in failures[0]
    assert "3 points: 2 done, 1 failed; reference insects: 5 done, 0 failed" in proc.stdout

    rows = read_table(out / "sweep.csv")
    doc = read_json(out / "sweep.json")
    varies = [_vary(hoverfly, "stroke_amplitude_deg=90:190:3")]
    columns = result_columns(varies, IDENTIFY_COLUMNS)
    assert list(rows[0]) == columns == doc["columns"]
    assert [r["key"] for r in rows] == ["p000", "p001", "p002"]
    assert [r["ok"] for r in rows] == [True, True, False]
    assert rows[2]["error"] in failures[0]
    assert all(rows[2][c] is None for c in columns[columns.index("trim_alpha_d_deg"):])

    grid = make_grid(varies)
    for point, row, entry in zip(grid[:2], rows, doc["points"]):
        expected, eigen = analyse_point(hoverfly, point)
        expected.update(identification(point, hoverfly)[0])
        for column in columns:
            _same(row[column], expected.get(column), column)
            _same(entry[column], expected.get(column), column)
        assert entry["eigen"]["modes"][0]["kind"] == row["mode1_kind"]
    refs = {r["insect"]: r for r in doc["references"]}
    assert set(refs) == {"hoverfly", "dronefly", "cranefly", "hawkmoth", "bumblebee"}
    assert all(r["ok"] for r in refs.values())
    # the base point is the hoverfly as its file stands: the same numbers as its reference
    assert rows[0]["rigid_body_difference"] == refs["hoverfly"]["rigid_body_difference"]
    # Wu & Sun (2012): the rigid-body model holds for the hoverfly, not for the hawkmoth
    assert refs["hawkmoth"]["rigid_body_difference"] > 5 * refs["hoverfly"]["rigid_body_difference"]
    for name in ("stability_map.png", "rigid_body.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_on_an_existing_scheduler(tmp_path, hoverfly):
    """--scheduler: the tasks run on a cluster this test started; its workers never imported
    rclpy; this process's environment is as it was (the nanny writes into os.environ)."""
    import os
    environment = dict(os.environ)
    from insect_sim.sweep.runner import sweep_client
    # the runner's own LocalCluster: it leaves this process's environment as it was
    with sweep_client(workers=2) as (client, _):
        address = client.scheduler.address
        out = tmp_path / "sweep"
        proc = _sweep("--insect", "hoverfly", "--vary", "wingbeat_frequency_hz=150:170:2",
                      "--vary", "wing_mass_fraction=0.001:0.003:2",
                      "--scheduler", address, "--out", str(out))
        assert proc.returncode == 0, proc.stderr
        assert f"scheduler {address} (2 workers)" in proc.stdout
        assert set(client.run(lambda: "rclpy" in sys.modules).values()) == {False}
        # glibc's own trim threshold in the workers, not distributed's 65536 (runner.py)
        assert set(client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_")).values()) == {None}
    assert dict(os.environ) == environment
    rows = read_table(out / "sweep.csv")
    assert [r["ok"] for r in rows] == [True] * 4
    for point, row in zip(make_grid([_vary(hoverfly, "wingbeat_frequency_hz=150:170:2"),
                                     _vary(hoverfly, "wing_mass_fraction=0.001:0.003:2")]), rows):
        expected, _ = analyse_point(hoverfly, point)
        for column, value in expected.items():
            _same(row[column], value, column)
    assert (out / "stability_map.png").exists() and not (out / "rigid_body.png").exists()
