"""flexaxis_sim."""
