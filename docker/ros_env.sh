# Sourced by every bash of a flexaxis container (BASH_ENV for `bash -c`, ~/.bashrc for interactive shells).
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
