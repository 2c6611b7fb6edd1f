"""Skills: typed units of behaviour, composed at runtime (sequence, fallback, retry, repeat-until)."""

from skillforge.skills.base import Outcome, Skill, SkillConfig, SkillResult
from skillforge.skills.composite import Condition, Fallback, Leaf, RepeatUntil, Retry, Sequence
from skillforge.skills.executor import SkillExecutor
from skillforge.skills.parser import parse_skills

__all__ = ["Condition", "Fallback", "Leaf", "Outcome", "RepeatUntil", "Retry", "Sequence", "Skill", "SkillConfig",
           "SkillExecutor", "SkillResult", "parse_skills"]
