"""Learner plugins."""
