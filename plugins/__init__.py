"""Learner and reward plugins that ship with skillforge."""
