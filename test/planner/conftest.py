"""Planner tests: pure numpy/scipy/ruckig, no ROS graph."""
