"""Node infrastructure shared by the flexaxis nodes (not the message contract).

- :mod:`.spin`: SIGINT/SIGTERM handling around the executor, so every node closes cleanly;
- :mod:`.parameters`: declarative ROS parameters (descriptors, ranges, one validating
  on-set callback); the tables import without rclpy.
"""
