"""ROS 2 launch file of the hover graph, for users with a full ROS 2 installation
(`ros2 launch insect_sim hover.launch.py insect:=hoverfly`). Here, where `launch` is not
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


def generate_launch_description():
    insect = LaunchConfiguration("insect")
    # one parameter file for every insect; the insect argument overrides its "insect"
    params = PathJoinSubstitution([FindPackageShare("insect_sim"), "config", "hover.yaml"])
    common = [params, {"insect": insect}]
    return LaunchDescription([
        DeclareLaunchArgument("insect", default_value="hoverfly",
                              description="hoverfly, dronefly, cranefly, hawkmoth, bumblebee or the "
                                          "path of an insect YAML file"),
        Node(package="insect_sim", executable="kinematics_node", name="wing_kinematics", parameters=common),
        Node(package="insect_sim", executable="aero_node", name="aero", parameters=common),
        Node(package="insect_sim", executable="estimator_node", name="stability_estimator",
             parameters=common),
        Node(package="insect_sim", executable="dynamics_node", name="dynamics", parameters=common),
        Node(package="insect_sim", executable="visualizer_node", name="visualizer", parameters=common),
    ])
