"""ROS 2 launch file of the hover graph, for users with a full ROS 2 installation
(`ros2 launch insect_sim hover.launch.py insect:=hoverfly`; a second graph beside it:
`ros2 launch insect_sim hover.launch.py insect:=hawkmoth namespace:=hm clock:=/hm/clock`). Here, where `launch` is not
installable, `insect-hover launch` does the same job (docs/node_graph.md). The graph's options are
`insect-hover launch`'s (`controller:=lqr controller_delay:=2 inflow:=uniform aero:=paper_derivatives`):
cli/launch_file.py reads them from that command and gives the nodes of its graph.

Kept to the launch API of every supported release (Jazzy's launch 3.4 and Kilted's 3.8/3.9): in
particular no list as a path component of PathJoinSubstitution (launch >= 3.8 only).
test/test_launch_file.py checks the calls against that allow-list and runs the file where the
launch tools are installed.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from insect_sim.cli.launch_file import launch_arguments, launch_graph

#: the executable (setup.py console script) of each node of the graph
EXECUTABLES = {"flight_controller": "flight_controller", "wing_kinematics": "kinematics_node",
               "aero": "aero_node", "stability_estimator": "estimator_node", "dynamics": "dynamics_node",
               "visualizer": "visualizer_node"}


def _graph_node(executable, name, common):
    """A node of the graph: in the graph's namespace, with the graph's clock (docs/node_graph.md,
    "Namespaces"; its frame prefix follows the namespace)."""
    return Node(package="insect_sim", executable=executable, name=name,
                namespace=LaunchConfiguration("namespace"), parameters=common,
                remappings=[("/clock", LaunchConfiguration("clock"))])


def _graph(context):
    """The nodes of `insect-hover launch`'s graph for the arguments (cli/launch_file.py: the same
    checks, nodes and parameters; a bad argument ends the launch with its one-line reason). Each
    gets the parameter file (one for every insect), then its parameters in that graph, which win:
    the insect, the load model, the controller, who waits for whom."""
    params = PathJoinSubstitution([FindPackageShare("insect_sim"), "config", "hover.yaml"])
    return [_graph_node(EXECUTABLES[name], name, [params, graph])
            for name, graph in launch_graph(context.launch_configurations)]


def generate_launch_description():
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
        # inflow, aero, controller, controller_delay, input_weight_scale, input_limit_deg, dither_deg:
        # the options of `insect-hover launch` (names, defaults, choices and help from its parser)
        *[DeclareLaunchArgument(argument.name, default_value=argument.default, description=argument.description,
                                choices=argument.choices) for argument in launch_arguments()],
        OpaqueFunction(function=_graph),
    ])
