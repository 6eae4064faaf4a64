"""ros2 launch flexaxis_sim bench.launch.py [params_file:=FILE]: planner, axis and monitor."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    default_params = os.path.join(get_package_share_directory("flexaxis_sim"), "config", "flexaxis.yaml")
    params = LaunchConfiguration("params_file")
    return LaunchDescription(
        [
            DeclareLaunchArgument("params_file", default_value=default_params, description="shared YAML parameter file"),
            Node(package="flexaxis_sim", executable="axis", name="axis", parameters=[params], output="screen"),
            Node(package="flexaxis_planner", executable="planner", name="planner", parameters=[params], output="screen"),
            Node(package="flexaxis_sim", executable="monitor", name="monitor", parameters=[params], output="screen"),
        ]
    )
