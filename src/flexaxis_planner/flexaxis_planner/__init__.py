"""flexaxis_planner."""
