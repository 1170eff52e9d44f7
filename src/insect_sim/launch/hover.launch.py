"""ROS 2 launch file of the hover graph, for users with a full ROS 2 installation
(`ros2 launch insect_sim hover.launch.py insect:=hoverfly`). Here, where `launch` is not
installable, `insect-hover launch` does the same job (docs/node_graph.md); this file is not
exercised by the tests for that reason.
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
    ])
