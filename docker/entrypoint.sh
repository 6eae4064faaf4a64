#!/bin/bash
# Source ROS and the workspace, then run the command (e.g. `ros2 run flexaxis_sim axis`).
set -e
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
exec "$@"
