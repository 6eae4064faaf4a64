"""The planner's ROS side: the node (the only module here that imports rclpy), its parameters and its pacing."""
