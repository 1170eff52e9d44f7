"""`insect-hover analyze-bag` on the sample bag: JSON keys, the offline estimate equal to the live
one recorded in the bag, PNGs written; bad input (corrupt, truncated, non-MCAP, non-ROS MCAP,
unknown topic, wrong insect) gets a clear error and writes nothing."""
import json
from pathlib import Path

import numpy as np
import pytest

from insect_sim.cli import analyze_bag as analyze_bag_cli
from insect_sim.cli.main import main as cli_main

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
    _code, doc, _out = json_run
    live = doc["live_vs_offline"]
    assert live["method"] == "stroboscopic"
    assert live["identical"] and live["matched"] == live["live_reports"] >= 10
    assert live["max_relative_difference"] <= 1e-12
    # independently of the comparison code: the bag's last live report against the offline modes
    streams, _bag = analyze_bag_cli.read_streams(SAMPLE)
    last = streams.identified[-1]
    offline = [complex(*z) for z in doc["identified"]["stroboscopic"]["eigenvalues_Uc"]]
    offline_modes = [z for z in offline if z.imag >= 0.0]
    np.testing.assert_allclose(np.array(offline_modes), np.array(last.eigenvalues_uc), rtol=0, atol=1e-12)
    # the derivative-based eigenvalues are the bag's own report
    deriv = [complex(*z) for z in doc["derivatives"]["eigenvalues_Uc"]]
    np.testing.assert_allclose(np.array([z for z in deriv if z.imag >= 0]),
                               np.array(streams.derivatives[-1].eigenvalues_uc), atol=1e-12)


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
    assert doc["live_vs_offline"]["identical"]
