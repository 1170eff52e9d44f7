"""`insect-hover analyze-bag` on the sample bag: JSON keys, the offline estimate equal to the live
one recorded in the bag (within the measured rounding sensitivity: the bag may come from another
machine), PNGs written; bad input (corrupt, truncated, non-MCAP, non-ROS MCAP,
unknown topic, wrong insect) gets a clear error and writes nothing."""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from insect_aero.insects import load_insect
from insect_sim.cli import analyze_bag as analyze_bag_cli
from insect_sim.cli.main import main as cli_main
from insect_stability.offline import (AGREEMENT_TOLERANCE, VERDICT_DIFFERENT, VERDICT_IDENTICAL, VERDICT_WITHIN_ROUNDING,
                                      live_comparison)

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO / "bags" / "hoverfly_seg10.mcap"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("analyze_bag") / "out"
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli_main(["analyze-bag", str(SAMPLE), "--json", "--out", str(out)])
    return code, json.loads(buf.getvalue()), out


def test_json_keys_and_files(json_run):
    code, doc, out = json_run
    assert code == 0
    for key in ("bag", "insect", "insect_from", "steps_per_wingbeat", "wingbeat_period_nd", "topics",
                "identified", "derivatives", "live_vs_offline", "segments", "paper_table4_Uc", "files"):
        assert key in doc, key
    assert doc["insect"] == "hoverfly" and doc["insect_from"] == "bag"
    assert doc["steps_per_wingbeat"] == 64
    assert set(doc["identified"]) == {"stroboscopic", "equation_error"}
    for method in doc["identified"].values():
        assert len(method["eigenvalues_Uc"]) == 4 and len(method["modes"]) == 3
        assert 0.99 < method["fit_quality"] <= 1.0
    assert [s["effective_step"] for s in doc["segments"]] == [64, 704, 1344, 1984]
    assert json.loads((out / "bag_analysis.json").read_text())["live_vs_offline"] == doc["live_vs_offline"]
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["eigenvalues.png", "mode_shapes.png"] + [f"responses_segment_{k}.png" for k in range(1, 5)]
    for name in pngs:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name


def test_offline_estimate_equals_the_live_one_in_the_bag(json_run):
    """The live numbers were recorded in the bag, possibly on another machine: compared within
    the measured rounding sensitivity (AGREEMENT_TOLERANCE; see
    test_the_tolerance_separates_rounding_from_a_real_difference), integers exactly."""
    _code, doc, _out = json_run
    live = doc["live_vs_offline"]
    assert live["method"] == "stroboscopic"
    assert live["agree"] and live["verdict"] in (VERDICT_IDENTICAL, VERDICT_WITHIN_ROUNDING)
    assert live["matched"] == live["live_reports"] >= 10 and live["differing_stamps_ns"] == []
    assert live["tolerance_relative"] == AGREEMENT_TOLERANCE
    assert live["max_relative_difference"] <= AGREEMENT_TOLERANCE
    assert live["max_a_matrix_relative_difference"] <= AGREEMENT_TOLERANCE
    # independently of the comparison code: the bag's last live report against the offline modes
    streams, _bag = analyze_bag_cli.read_streams(SAMPLE)
    last = streams.identified[-1]
    offline = [complex(*z) for z in doc["identified"]["stroboscopic"]["eigenvalues_Uc"]]
    offline_modes = np.array([z for z in offline if z.imag >= 0.0])
    assert doc["identified"]["stroboscopic"]["n_samples"] == last.n_samples
    assert doc["identified"]["stroboscopic"]["converged"] == last.converged
    scale = np.max(np.abs(offline_modes))
    np.testing.assert_allclose(offline_modes, np.array(last.eigenvalues_uc), rtol=0,
                               atol=AGREEMENT_TOLERANCE * scale)
    # the derivative-based eigenvalues are the eigenvalues of the bag's own derivative A, computed
    # now: measured 1-ulp sensitivity of those eigenvalues to A, 9.4e-16 relative (20 draws);
    # 1e-12 relative is ~1000x that
    deriv = np.array([complex(*z) for z in doc["derivatives"]["eigenvalues_Uc"]])
    deriv = deriv[deriv.imag >= 0]
    np.testing.assert_allclose(deriv, np.array(streams.derivatives[-1].eigenvalues_uc), rtol=0,
                               atol=1e-12 * np.max(np.abs(deriv)))


def _perturbed(streams, dx_nd):
    return dataclasses.replace(streams, states=dataclasses.replace(streams.states, dx_nd=dx_nd))


def test_the_tolerance_separates_rounding_from_a_real_difference():
    """The measurement behind AGREEMENT_TOLERANCE, repeated: every recorded deviation moved by
    1 ulp (random direction) is a rounding-sized change and stays within the tolerance with a
    margin of 30 (measured: 8e-13 eigenvalues, 3.8e-12 A); one sample changed by 1e-9
    (relative) is a real difference and is called DIFFERENT (measured: 1.6e-6, 6.7e-6)."""
    streams, _bag = analyze_bag_cli.read_streams(SAMPLE)
    insect = load_insect("hoverfly")
    dx = streams.states.dx_nd
    rng = np.random.default_rng(2024)
    for _ in range(3):
        one_ulp = np.nextafter(dx, np.where(rng.random(dx.shape) < 0.5, -np.inf, np.inf))
        c = live_comparison(_perturbed(streams, one_ulp), insect)
        assert c.verdict == VERDICT_WITHIN_ROUNDING, c
        assert 0 < c.max_relative_difference < AGREEMENT_TOLERANCE / 30, c
        assert 0 < c.max_a_relative_difference < AGREEMENT_TOLERANCE / 30, c
    spw = 64
    k = int(np.nonzero(streams.states.step == 3 * spw)[0][0])
    changed = dx.copy()
    changed[k] *= 1 + 1e-9
    c = live_comparison(_perturbed(streams, changed), insect)
    assert c.verdict == VERDICT_DIFFERENT and c.max_relative_difference > 1000 * AGREEMENT_TOLERANCE
    assert c.differing_stamps_ns and min(c.differing_stamps_ns) >= int(streams.states.stamp_ns[k])


def test_tables_on_stdout(capsys):
    assert cli_main(["analyze-bag", str(SAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "IDENTICAL" in out and "paper Table 4" in out and "identified stroboscopic" in out
    assert "segment 4: dθ = 0.005" in out


def _non_ros_mcap(path: Path) -> Path:
    from mcap.writer import Writer
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="test")
        sid = w.register_schema(name="x", encoding="jsonschema", data=b"{}")
        cid = w.register_channel(topic="/x", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=1, data=b"{}", publish_time=1)
        w.finish()
    return path


def _bad_file(kind: str, tmp: Path) -> Path:
    data = SAMPLE.read_bytes()
    path = tmp / f"{kind}.mcap"
    if kind == "corrupt":
        mid = len(data) // 2
        path.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid:mid + 64]) + data[mid + 64:])
    elif kind == "truncated":
        path.write_bytes(data[: int(len(data) * 0.6)])
    elif kind == "not_mcap":
        path.write_text("this is not an MCAP file\n")
    elif kind == "non_ros":
        _non_ros_mcap(path)
    elif kind == "missing":
        pass
    return path


@pytest.mark.parametrize("kind, words", [
    ("corrupt", ("crc", "corrupt")), ("truncated", ("truncated",)), ("not_mcap", ("mcap",)),
    ("non_ros", ("ros2",)), ("missing", ("no such file",))])
def test_bad_bag_is_refused_and_nothing_is_written(tmp_path, capsys, kind, words):
    path = _bad_file(kind, tmp_path)
    out = tmp_path / "out"
    assert cli_main(["analyze-bag", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "analyze-bag: error:" in err and str(path) in err
    assert any(w in err.lower() for w in words), err
    assert not out.exists()


def test_unknown_topic_lists_the_bags_topics(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli_main(["analyze-bag", str(SAMPLE), "--state-topic", "/no/such/topic", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "/no/such/topic" in err and "/insect/body_state" in err and "BodyState" in err
    assert not out.exists()


def test_wrong_insect_override_is_detected(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli_main(["analyze-bag", str(SAMPLE), "--insect", "dronefly", "--out", str(out)]) != 0
    err = capsys.readouterr().err
    assert "another insect" in err
    assert not out.exists()
    assert cli_main(["analyze-bag", str(SAMPLE), "--insect", "no_such_insect"]) == 2


def test_recovered_truncated_bag_is_analysed(tmp_path, capsys):
    """--recover reads the complete chunks of a cut file (fewer states, still analysable)."""
    path = _bad_file("truncated", tmp_path)
    code = cli_main(["analyze-bag", str(path), "--recover", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "not finalised" in captured.err
    doc = json.loads(captured.out)
    assert doc["live_vs_offline"]["agree"]
