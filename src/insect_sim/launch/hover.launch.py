"""ROS 2 launch file of the hover graph, for users with a full ROS 2 installation
(`ros2 launch insect_sim hover.launch.py insect:=hoverfly`; a second graph beside it:
`ros2 launch insect_sim hover.launch.py insect:=hawkmoth namespace:=hm clock:=/hm/clock`). Here, where `launch` is not
installable, `insect-hover launch` does the same job (docs/node_graph.md).

Kept to the launch API of every supported release (Jazzy's launch 3.4 and Kilted's 3.8/3.9): in
particular no list as a path component of PathJoinSubstitution (launch >= 3.8 only).
test/test_launch_file.py checks the calls against that allow-list and runs the file where the
launch tools are installed.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _graph_node(executable, name, common):
    """A node of the graph: in the graph's namespace, with the graph's clock (docs/node_graph.md,
    "Namespaces"; its frame prefix follows the namespace)."""
    return Node(package="insect_sim", executable=executable, name=name,
                namespace=LaunchConfiguration("namespace"), parameters=common,
                remappings=[("/clock", LaunchConfiguration("clock"))])


def generate_launch_description():
    insect = LaunchConfiguration("insect")
    # one parameter file for every insect; the insect argument overrides its "insect"
    params = PathJoinSubstitution([FindPackageShare("insect_sim"), "config", "hover.yaml"])
    common = [params, {"insect": insect}]
    return LaunchDescription([
        DeclareLaunchArgument("insect", default_value="hoverfly",
                              description="hoverfly, dronefly, cranefly, hawkmoth, bumblebee or the "
                                          "path of an insect YAML file"),
        DeclareLaunchArgument("namespace", default_value="insect",
                              description="namespace of the graph's topics and services (a second graph "
                                          "on the domain: e.g. hf, with clock:=/hf/clock)"),
        DeclareLaunchArgument("clock", default_value="/clock",
                              description="the graph's simulated-time topic: /clock for one graph, "
                                          "/<namespace>/clock for a graph beside others"),
        _graph_node("kinematics_node", "wing_kinematics", common),
        _graph_node("aero_node", "aero", common),
        _graph_node("estimator_node", "stability_estimator", common),
        _graph_node("dynamics_node", "dynamics", common),
        _graph_node("visualizer_node", "visualizer", common),
    ])
