"""The simulated axis node and the monitor node, each beside its parameter table.

The tables (:mod:`.axis_params`, :mod:`.monitor_params`) import without rclpy, so the
analysis can read the monitor's defaults from the same table the node declares.
"""
