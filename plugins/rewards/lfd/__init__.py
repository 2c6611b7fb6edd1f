"""Rewards learned from demonstration videos: the seed paper's eqs. (8)-(10), computed with a context translator."""
