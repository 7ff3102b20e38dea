"""ROS 2 launch file: the rsra-hil node graph with the same parameters as ``rsra run``.

On a real ROS 2 install (launch is not installable from the PyPI wheels, so
``rsra run`` is this project's own launcher; both start the same executables):

    ros2 launch rsra_common rsra_hover.launch.py
    ros2 launch rsra_common rsra_hover.launch.py params_file:=runs/hover/params.yaml

``params_file`` defaults to the shipped ``config/params/rsra.yaml`` (the paper's
hover case); ``rsra run`` writes a complete one per run (``<run>/params.yaml``).
``record:=false`` leaves the recorder out. The simulator owns time (/clock) and
every node runs on sim time.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

GRAPH = (  # (package, executable, node name), started in this order
    ("rsra_tools", "recorder", "rsra_recorder"),
    ("vibration_controller", "controller_node", "vibration_controller"),
    ("rsra_sim", "sas_node", "rsra_sas"),
    ("rsra_sim", "sim_node", "rsra_simulator"),
)


def generate_launch_description():
    params = LaunchConfiguration("params_file")
    default_params = PathJoinSubstitution(
        [FindPackageShare("rsra_common"), "config", "params", "rsra.yaml"])
    nodes = [
        Node(package=pkg, executable=exe, name=name, output="screen", parameters=[params],
             condition=IfCondition(LaunchConfiguration("record")) if exe == "recorder" else None)
        for pkg, exe, name in GRAPH
    ]
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="ROS 2 parameters file (rsra run writes one per run)"),
        DeclareLaunchArgument("record", default_value="true", description="start the recorder"),
        *nodes,
    ])
