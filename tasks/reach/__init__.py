"""Reach: move the tool centre point to a random target (the pipeline proof task)."""
