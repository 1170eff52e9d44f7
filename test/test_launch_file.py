"""src/insect_sim/launch/hover.launch.py: it keeps to the launch API that every supported ROS 2
release has, and it runs where the ROS 2 launch tools are installed.

- The API check always runs: the file is parsed with ``ast`` and may import, call and pass only
  what is in ALLOWED. Each entry exists, with these arguments, in the launch / launch_ros of ROS 2
  Jazzy (launch 3.4.x) and Kilted (3.8/3.9) (read in ros2/launch and ros2/launch_ros):
  ``PathJoinSubstitution(substitutions: Iterable[Text | Substitution])`` takes strings and
  substitutions as components; a *list* as one component (ros2/launch#838) exists only from
  launch 3.8 and fails on Jazzy with "Failed to normalize given item of type <class 'list'>".
- The graph options (inflow, aero, controller and its settings) are `insect-hover launch`'s:
  the same names, defaults and choices as that command's parser, and for the same options the
  file starts the same nodes with the same parameters as the command's graph. Checked by running
  the file's own code (generate_launch_description and its OpaqueFunction) with stand-ins that
  record the calls of the allow-listed launch API, since the real ``launch`` cannot be imported
  here; the nodes themselves are real (test_parameter_files.py builds them from these parameters).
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
    ("launch.actions", "DeclareLaunchArgument"): {"default_value", "description", "choices"},
    ("launch.actions", "OpaqueFunction"): {"function"},
    ("launch.substitutions", "LaunchConfiguration"): set(),
    ("launch.substitutions", "PathJoinSubstitution"): set(),
    ("launch_ros.actions", "Node"): {"package", "executable", "name", "namespace", "parameters",
                                     "output", "arguments", "remappings"},
    ("launch_ros.substitutions", "FindPackageShare"): set(),
    # the project's own: the graph options and nodes of `insect-hover launch` (no launch API)
    ("insect_sim.cli.launch_file", "launch_arguments"): set(),
    ("insect_sim.cli.launch_file", "launch_graph"): set(),
}
#: the launch API's modules (the rest of ALLOWED is the project's own)
LAUNCH_MODULES = ("launch", "launch.actions", "launch.substitutions", "launch_ros", "launch_ros.actions",
                  "launch_ros.substitutions")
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


# ------------------------------------------------------------------ the graph options
#: launch-file arguments and the `insect-hover launch` options that mean the same (written out:
#: the correspondence the user reads in docs/node_graph.md)
SAME_OPTIONS = [
    ({}, []),
    ({"controller": "lqr", "controller_delay": "2", "input_weight_scale": "10", "input_limit_deg": "5",
      "dither_deg": "0.2"},
     ["--controller", "lqr", "--controller-delay", "2", "--input-weight-scale", "10", "--input-limit-deg", "5",
      "--dither-deg", "0.2"]),
    ({"inflow": "uniform:1.2"}, ["--inflow", "uniform:1.2"]),
    ({"insect": "dronefly", "aero": "paper_derivatives", "controller": "paper"},
     ["--insect", "dronefly", "--aero", "paper_derivatives", "--controller", "paper"]),
]


def _command_parser():
    """`insect-hover launch`'s parser, as the CLI builds it (cli/main.py)."""
    from insect_sim.cli import launch
    from insect_sim.cli.main import Parser
    parser = Parser(prog="insect-hover launch")
    launch.add_arguments(parser)
    return parser


def test_graph_arguments_are_the_options_of_insect_hover_launch():
    """Same names (the option's dest), defaults and choices; every option that picks the load
    model or the controller is one."""
    from insect_sim.cli.launch_file import NOT_GIVEN, launch_arguments
    parser = _command_parser()
    by_dest = {a.dest: a for a in parser._actions}
    arguments = launch_arguments()
    assert [a.name for a in arguments] == ["inflow", "aero", "controller", "controller_delay",
                                           "input_weight_scale", "input_limit_deg", "dither_deg"]
    for argument in arguments:
        option = by_dest[argument.name]
        assert argument.default == (NOT_GIVEN if option.default is None else str(option.default))
        assert argument.choices == (list(option.choices) if option.choices else None)
        assert argument.description
    from insect_sim.dynamics.paper_loads import AERO_MODELS
    from insect_stability.control_design import DESIGNS
    assert {a.name: a.choices for a in arguments}["aero"] == list(AERO_MODELS)
    assert {a.name: a.choices for a in arguments}["controller"] == ["off", *DESIGNS]


class _Recorded:
    """A call of an allow-listed launch API, recorded by the stand-ins of :func:`_load_launch_file`."""

    def __init__(self, api: str, *args, **kwargs):
        self.api, self.args, self.kwargs = api, args, kwargs


def _load_launch_file(monkeypatch):
    """hover.launch.py imported with stand-ins for the launch API (every allow-listed name, and
    only those: each returns a record of its call), the project's own imports real."""
    import types
    for module in LAUNCH_MODULES:
        stand_in = types.ModuleType(module)
        for (owner, name) in ALLOWED:
            if owner == module:
                setattr(stand_in, name, lambda *a, _api=name, **kw: _Recorded(_api, *a, **kw))
        monkeypatch.setitem(sys.modules, module, stand_in)
    spec = importlib.util.spec_from_file_location("hover_launch_under_test", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _launched_nodes(monkeypatch, given: dict) -> list[_Recorded]:
    """The Node actions the launch file's description gives for the arguments ``given`` (the
    others at their declared defaults, as DeclareLaunchArgument sets them)."""
    import types
    description = _load_launch_file(monkeypatch).generate_launch_description()
    assert description.api == "LaunchDescription"
    entities = description.args[0]
    declared = {e.args[0]: e.kwargs["default_value"] for e in entities if e.api == "DeclareLaunchArgument"}
    assert set(given) <= set(declared), set(given) - set(declared)
    opaque = [e for e in entities if e.api == "OpaqueFunction"]
    assert len(opaque) == 1 and entities[-1] is opaque[0]    # after the arguments it reads
    context = types.SimpleNamespace(launch_configurations={**declared, **given})
    nodes = opaque[0].kwargs["function"](context)
    assert all(n.api == "Node" for n in nodes)
    return nodes


def test_node_command_parameters_read_back():
    """ros_params_of inverts ros_param (the launcher's parameters, read back for the launch file)."""
    from insect_sim.graph.launcher import node_command, ros_params_of
    params = {"insect": "hoverfly", "flag": True, "off": False, "count": 3, "scale": 1e-05, "limit": 10.0,
              "inf": float("inf"), "names": ["a=b", "it's"], "number_text": "12", "json": '{"x": [1, 2]}'}
    assert ros_params_of(node_command("insect_sim.nodes.aero_node", params, namespace="/hf")) == params


def _node_class(module_name: str):
    """The rclpy node class that a node executable's module defines."""
    import importlib

    from rclpy.node import Node
    module = importlib.import_module(module_name)
    found = [c for c in vars(module).values()
             if isinstance(c, type) and issubclass(c, Node) and c.__module__ == module_name]
    assert len(found) == 1, (module_name, found)
    return found[0]


@pytest.mark.parametrize("given, options", SAME_OPTIONS, ids=["defaults", "lqr", "uniform", "paper-derivatives"])
def test_launch_file_starts_the_graph_of_insect_hover_launch(monkeypatch, tmp_path, ros_context, given, options):
    """For the same options, the file's nodes are those of `insect-hover launch`'s graph (run
    until stopped) and each real node, given its parameters as launch_ros gives them (the
    parameter file, then a file of the node's own; its name and namespace), has every parameter
    of the launcher's command for that node, with the same value."""
    import importlib.metadata

    import yaml

    from insect_sim.cli.launch import check_options, graph_specs
    from insect_sim.graph.launcher import ros_params_of
    args = _command_parser().parse_args(options)
    specs = graph_specs(args, check_options(args))
    nodes = _launched_nodes(monkeypatch, given)
    assert [n.kwargs["name"] for n in nodes] == [s.name for s in specs]
    scripts = {ep.name: ep.module for ep in importlib.metadata.entry_points(group="console_scripts")}
    file_path = REPO / "src" / "insect_sim" / "config" / "hover.yaml"
    for node, spec in zip(nodes, specs):
        module = spec.argv[spec.argv.index("-m") + 1]
        assert scripts[node.kwargs["executable"]] == module, spec.name
        assert node.kwargs["package"] == "insect_sim"
        path, own = node.kwargs["parameters"]
        assert path.api == "PathJoinSubstitution" and path.args[0][1:] == ["config", "hover.yaml"]
        assert [r.args for r in node.kwargs["remappings"][0][1:]] == [("clock",)]
        # launch_ros writes a node's dict under its full name when name and namespace are given
        # (launch_ros Node._create_params_file_from_dict), so it wins over every "/**..." section
        own_path = tmp_path / f"{spec.name}.yaml"
        own_path.write_text(yaml.safe_dump({f"/insect/{spec.name}": {"ros__parameters": own}}))
        real = _node_class(module)(context=ros_context, cli_args=[
            "--ros-args", "-r", f"__node:={spec.name}", "-r", "__ns:=/insect",
            "--params-file", str(file_path), "--params-file", str(own_path)])
        try:
            for key, value in ros_params_of(spec.argv).items():
                assert real.get_parameter(key).value == value, (spec.name, key)
        finally:
            real.destroy_node()


@pytest.mark.parametrize("given, message", [
    ({"controller": "pid"}, r"^controller:=pid: invalid choice: 'pid'"),
    ({"controller": "paper", "controller_delay": "9"}, r"^controller_delay:=9: must be at most 8, got 9$"),
    ({"controller": "paper", "controller_delay": "x"}, r"^controller_delay:=x: not an integer: 'x'$"),
    ({"controller_delay": "2"}, r"^controller_delay: needs controller paper or lqr$"),
    ({"controller": "lqr", "input_weight_scale": "0"}, r"^input_weight_scale:=0: must be positive"),
    ({"controller": "paper", "input_limit_deg": "25"}, r"^input_limit_deg: the input limit must be > 0 and <= 20"),
    ({"controller": "paper", "dither_deg": "3"}, r"^dither_deg: the dither must be >= 0 and <= 2 deg"),
    ({"controller": "paper", "dither_deg": "nan"}, r"^dither_deg:=nan: must be finite"),
    ({"inflow": "local:1:48"}, r"^inflow: .*n_sectors must be an integer in \[2, 32\]"),
    ({"inflow": "uniform:9"}, r"^inflow: .*induced_power_factor"),
    ({"aero": "cfd"}, r"^aero:=cfd: invalid choice: 'cfd'"),
    ({"aero": "paper_derivatives", "insect": "bumblebee"}, r"^aero paper_derivatives: the paper has no Table 3"),
    ({"insect": "nosuchinsect"}, r"^unknown insect 'nosuchinsect'"),
], ids=lambda v: "-".join(f"{k}={x}" for k, x in v.items()) if isinstance(v, dict) else None)
def test_bad_graph_argument_is_one_line_naming_it(monkeypatch, given, message):
    """A bad argument ends the launch (the OpaqueFunction raises before any node starts) with
    one line that names it in the launch file's words."""
    import re

    from insect_sim.cli.arguments import UsageError
    with pytest.raises(UsageError) as raised:
        _launched_nodes(monkeypatch, given)
    text = str(raised.value)
    assert "\n" not in text and re.search(message, text), text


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
