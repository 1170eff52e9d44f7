"""`insect-hover demo` end to end with small settings (4-wingbeat segments): analysis tables, a
recorded bus run of the real graph, online and offline identification, the report with its
figures; and bad input."""
import re
import subprocess
import sys



#: hang guards, never speed requirements: the demo ends when its bus run has made its steps
BUS_RUN_GUARD_S = 1200
HANG_GUARD_S = 1800


def test_demo_end_to_end(tmp_path, ros_env):
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "insect_sim.cli.main", "demo", "--segment-wingbeats", "4",
                           "--timeout", str(BUS_RUN_GUARD_S), "--out", str(out)], env=ros_env,
                          capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for k in range(1, 6):
        assert f"[demo {k}/5]" in proc.stderr
    assert "[launch] wingbeat" in proc.stderr           # the bus run's progress is shown
    assert f"report: {out / 'report.md'}" in proc.stdout
    assert "Table 4 - eigenvalues" in proc.stdout        # the analysis tables against the paper
    for name in ("analysis.json", "analysis.md", "run.mcap", "bag_analysis/bag_analysis.json", "report.md"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    for heading in ("## 1. Analysis against the paper", "## 2. Eigenvalues", "## 3. Figures",
                    "## 4. Open loop vs closed loop (flight controller)"):
        assert heading in report
    live = [line for line in report.splitlines() if "live vs offline" in line]
    assert live and "IDENTICAL" in live[0], live
    assert "paper Table 4" in report and "Table 5" in report
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert len(images) == 9
    assert "hover.gif" in images           # the run drawn from the bag (insect-hover render)
    assert (out / "closed_loop" / "responses.png").is_file()
    for image in images:
        path = out / image
        assert path.is_file() and path.stat().st_size > 10_000, image


def test_demo_unknown_insect_is_refused(tmp_path, ros_env):
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "insect_sim.cli.main", "demo", "--insect", "no_such_insect",
                           "--out", str(out)], env=ros_env, capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert proc.returncode == 2
    assert "insect-hover demo: error:" in proc.stderr and "no_such_insect" in proc.stderr
    assert not out.exists()
