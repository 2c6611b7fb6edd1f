"""Skill plugins that ship with skillforge."""
