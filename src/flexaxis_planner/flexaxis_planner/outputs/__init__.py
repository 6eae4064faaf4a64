"""What the planner hands to controllers other than its own setpoint stream (ros2_control's contracts).

- :mod:`.jtc`: a move as the points of one ``trajectory_msgs/JointTrajectory``
  (:func:`trajectory_points`), and what a ``joint_trajectory_controller`` makes of them
  between the points (:func:`jtc_interpolate`).
"""
