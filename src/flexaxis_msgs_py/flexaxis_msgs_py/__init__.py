"""flexaxis_msgs_py."""
