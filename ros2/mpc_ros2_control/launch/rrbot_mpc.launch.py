# Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
"""RRBot with the MPC controller: robot_state_publisher, ros2_control_node, and spawners.

A snippet to adapt: the <ros2_control> tag of rrbot/description/rrbot.urdf names the
project's own simulator (rrbot/SimulatedRRBot); replace it with a hardware plugin you have,
e.g. gz_ros2_control/GazeboSimSystem (with Gazebo), before launching.

    ros2 launch mpc_ros2_control rrbot_mpc.launch.py urdf:=/path/to/rrbot.urdf
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _nodes(context):
    with open(LaunchConfiguration("urdf").perform(context), encoding="utf-8") as f:
        robot_description = {"robot_description": f.read()}
    controllers = PathJoinSubstitution(
        [FindPackageShare("mpc_ros2_control"), "config", "rrbot_controllers.yaml"]
    )
    return [
        Node(
            package="robot_state_publisher",
            executable="robot_state_publisher",
            parameters=[robot_description],
        ),
        # Jazzy's controller_manager takes robot_description from the topic
        # robot_state_publisher publishes, and hands it to the controllers too.
        Node(
            package="controller_manager",
            executable="ros2_control_node",
            parameters=[controllers],
            output="screen",
        ),
        Node(
            package="controller_manager",
            executable="spawner",
            arguments=["joint_state_broadcaster"],
        ),
        # The MPC controller: loaded, configured (model from the URDF, solver built, buffers
        # allocated) and activated.
        Node(
            package="controller_manager",
            executable="spawner",
            arguments=["mpc_controller", "--param-file", controllers],
        ),
    ]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("urdf", description="Path to the RRBot URDF"),
            OpaqueFunction(function=_nodes),
        ]
    )
