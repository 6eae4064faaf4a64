#!/bin/bash
# The environment of every flexaxis container: ROS Jazzy and the workspace, sourced.
# It is the image's ENTRYPOINT (`entrypoint.sh CMD...` runs CMD), and /usr/local/bin/ros2 and
# /usr/local/bin/flexaxis are links to it, so that `docker compose exec SERVICE ros2 ...` (which
# bypasses the ENTRYPOINT) gets the same environment; BASH_ENV and ~/.bashrc source it for shells.
set -e
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
case "$(basename "$0")" in
  ros2) exec /opt/ros/jazzy/bin/ros2 "$@" ;;
  flexaxis) exec /ws/install/flexaxis_planner/lib/flexaxis_planner/flexaxis "$@" ;;
  *) exec "$@" ;;
esac
