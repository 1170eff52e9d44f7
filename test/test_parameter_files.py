"""The ROS parameter file of the graph (one for every insect, the insect is a parameter): every
parameter it sets is one the nodes declare, with a value the node accepts (nodes built
in-process from the file's values)."""

from pathlib import Path

import pytest
import yaml

from insect_aero.insects import BUILTIN_INSECTS, load_insect

CONFIG = Path(__file__).resolve().parents[1] / "src" / "insect_sim" / "config"


LAUNCH = CONFIG.parent / "launch" / "hover.launch.py"


def test_one_parameter_file_and_the_insect_is_an_argument():
    assert sorted(p.name for p in CONFIG.glob("*.yaml")) == ["hover.yaml"]
    data = yaml.safe_load((CONFIG / "hover.yaml").read_text())
    assert data["/**"]["ros__parameters"]["insect"] == "hoverfly"
    # the launch file gives every node the file, then its parameters in the graph, the insect
    # argument among them (test_launch_file.py: the nodes have them)
    assert '"hover.yaml"' in LAUNCH.read_text()


@pytest.mark.parametrize("insect", BUILTIN_INSECTS)
def test_every_builtin_insect_is_a_valid_insect_argument(insect):
    assert load_insect(insect).name == insect


def test_file_parameters_are_declared_by_the_nodes(ros_context):
    from rclpy.parameter import Parameter

    from insect_sim.nodes.aero_node import AeroNode
    from insect_sim.nodes.dynamics_node import DynamicsNode
    from insect_sim.nodes.kinematics_node import KinematicsNode
    from insect_sim.nodes.estimator_node import EstimatorNode
    from insect_sim.nodes.flight_controller_node import FlightControllerNode

    data = yaml.safe_load((CONFIG / "hover.yaml").read_text())
    common = data["/**"]["ros__parameters"]
    for cls, name in ((KinematicsNode, "wing_kinematics"), (AeroNode, "aero"),
                      (EstimatorNode, "stability_estimator"), (DynamicsNode, "dynamics"),
                      (FlightControllerNode, "flight_controller")):
        values = {**common, **data[f"/**/{name}"]["ros__parameters"]}
        node = cls(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        try:
            assert node.get_name() == name
            for key, value in values.items():
                assert node.get_parameter(key).value == value, (name, key)
        finally:
            node.destroy_node()


@pytest.mark.parametrize("namespace", ["/insect", "/hf"])
def test_file_sections_reach_the_nodes_in_any_namespace(ros_context, namespace):
    """rcl applies a section "NAME" only to the node /NAME; the file's "/**/NAME" sections reach
    the graph's nodes in whatever namespace they run (read back from a node given the file)."""
    from insect_sim.nodes.dynamics_node import DynamicsNode
    data = yaml.safe_load((CONFIG / "hover.yaml").read_text())
    node = DynamicsNode(context=ros_context, cli_args=[
        "--ros-args", "-r", f"__ns:={namespace}", "--params-file", str(CONFIG / "hover.yaml")])
    try:
        assert node.get_namespace() == namespace
        assert data["/**/dynamics"]["ros__parameters"]["min_state_subscribers"] == 2
        assert node.get_parameter("min_state_subscribers").value == 2     # the node's default: 1
    finally:
        node.destroy_node()
