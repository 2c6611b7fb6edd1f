"""Tracing of runs to Rerun recordings, and reading them back."""
