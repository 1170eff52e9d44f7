"""src/insect_sim/launch/hover.launch.py: it keeps to the launch API that every supported ROS 2
release has, and it runs where the ROS 2 launch tools are installed.

- The API check always runs: the file is parsed with ``ast`` and may import, call and pass only
  what is in ALLOWED. Each entry exists, with these arguments, in the launch / launch_ros of ROS 2
  Jazzy (launch 3.4.x) and Kilted (3.8/3.9) (read in ros2/launch and ros2/launch_ros):
  ``PathJoinSubstitution(substitutions: Iterable[Text | Substitution])`` takes strings and
  substitutions as components; a *list* as one component (ros2/launch#838) exists only from
  launch 3.8 and fails on Jazzy with "Failed to normalize given item of type <class 'list'>".
- The run needs ``launch`` and ``launch_ros``, which are not installable from PyPI (the PyPI
  package named ``launch`` is an unrelated project): skipped here, saying so.
"""
from __future__ import annotations

import ast
import importlib.util
import os
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAUNCH_FILE = REPO / "src" / "insect_sim" / "launch" / "hover.launch.py"
HANG_GUARD_S = 600.0

#: (module, name) -> the keyword arguments the file may pass (None: a module-level import only)
ALLOWED = {
    ("launch", "LaunchDescription"): set(),
    ("launch.actions", "DeclareLaunchArgument"): {"default_value", "description"},
    ("launch.substitutions", "LaunchConfiguration"): set(),
    ("launch.substitutions", "PathJoinSubstitution"): set(),
    ("launch_ros.actions", "Node"): {"package", "executable", "name", "namespace", "parameters",
                                     "output", "arguments", "remappings"},
    ("launch_ros.substitutions", "FindPackageShare"): set(),
}
#: calls of Python itself the file may make
BUILTINS = {"dict", "list"}


def _tree() -> ast.Module:
    return ast.parse(LAUNCH_FILE.read_text(), filename=str(LAUNCH_FILE))


def test_launch_file_uses_only_apis_of_every_supported_launch_release():
    tree = _tree()
    imported = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            pytest.fail(f"line {node.lineno}: 'import {node.names[0].name}': import names from the "
                        f"allowed modules instead")
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                key = (node.module, alias.name)
                assert key in ALLOWED, f"line {node.lineno}: {key} is not in the allow-list"
                imported[alias.asname or alias.name] = key
    defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in defined
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        assert isinstance(func, ast.Name), f"line {node.lineno}: only plain calls of imported names"
        if func.id in BUILTINS or func.id in defined:
            continue
        assert func.id in imported, f"line {node.lineno}: {func.id}() is not an allowed API"
        key = imported[func.id]
        for keyword in node.keywords:
            assert keyword.arg in ALLOWED[key], f"line {node.lineno}: {func.id}({keyword.arg}=...) not allowed"
        if key[1] == "PathJoinSubstitution":
            assert len(node.args) == 1 and isinstance(node.args[0], ast.List), \
                f"line {node.lineno}: PathJoinSubstitution takes one list of components"
            for part in node.args[0].elts:
                assert not isinstance(part, (ast.List, ast.Tuple)), \
                    f"line {part.lineno}: a list as a path component needs launch >= 3.8 (ros2/launch#838)"


def test_allow_list_check_catches_a_list_component(tmp_path, monkeypatch):
    """The check above can fail: a file with the launch 3.8-only form is refused."""
    bad = tmp_path / "bad.launch.py"
    bad.write_text(LAUNCH_FILE.read_text().replace(
        'PathJoinSubstitution([FindPackageShare("insect_sim"), "config", "hover.yaml"])',
        'PathJoinSubstitution([FindPackageShare("insect_sim"), ["config/", "hover.yaml"]])'))
    assert bad.read_text() != LAUNCH_FILE.read_text()
    monkeypatch.setattr(sys.modules[__name__], "LAUNCH_FILE", bad)
    with pytest.raises(AssertionError, match="ros2/launch#838"):
        test_launch_file_uses_only_apis_of_every_supported_launch_release()


def _launch_importable() -> bool:
    if importlib.util.find_spec("launch_ros") is None or importlib.util.find_spec("launch") is None:
        return False
    import launch
    return hasattr(launch, "LaunchDescription")


LAUNCH_SCRIPT = """
import sys
from launch import LaunchService
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from ament_index_python.packages import get_package_share_directory
path = get_package_share_directory('insect_sim') + '/launch/hover.launch.py'
service = LaunchService(argv=sys.argv[1:])
service.include_launch_description(IncludeLaunchDescription(PythonLaunchDescriptionSource(path),
                                                            launch_arguments=[('insect', 'hoverfly')]))
sys.exit(service.run())
"""


@pytest.mark.skipif(not _launch_importable(),
                    reason="ROS 2 launch/launch_ros are not importable here: they are not installable "
                           "from PyPI (only the launch-file API check runs)")
def test_ros2_launch_runs_the_graph(ros_env, ros_context, child_process):
    """`ros2 launch insect_sim hover.launch.py insect:=hoverfly`, as ros2launch does it, from the
    installed share directory: the graph steps (a /clock reader sees steps go by); stopped with
    SIGINT."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock

    from insect_sim.graph.contract import LOCKSTEP_QOS, TOPIC_CLOCK
    node = rclpy.create_node("launch_probe", context=ros_context)
    ticks = []
    node.create_subscription(Clock, TOPIC_CLOCK, ticks.append, LOCKSTEP_QOS)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(node)
    child = child_process("-c", LAUNCH_SCRIPT, env={**os.environ, **ros_env})
    try:
        last, since = 0, time.monotonic()
        while len(ticks) < 200:
            executor.spin_once(timeout_sec=0.05)
            if len(ticks) != last:
                last, since = len(ticks), time.monotonic()
            assert time.monotonic() - since < HANG_GUARD_S, child.output()
            assert child.popen.poll() is None, child.output()
    finally:
        executor.shutdown()
        node.destroy_node()
    import signal
    child.send(signal.SIGINT)
    assert child.wait() in (0, 130), child.output()   # LaunchService ends a SIGINT run with 0
