"""Composing skills without code: sequence, fallback, retry(n) and repeat-until, as tree nodes."""

from __future__ import annotations

from dataclasses import dataclass, field

from skillforge.skills.base import Skill, SkillResult


@dataclass
class Leaf:
    """One primitive skill in a tree, with the position of its text in the expression."""

    skill: Skill
    position: int = 0

    @property
    def name(self) -> str:
        return self.skill.name

    def describe(self) -> str:
        return self.skill.describe()


@dataclass
class Sequence:
    """Runs children in order; fails at the first child that fails."""

    children: list[Node]
    name: str = "sequence"

    def describe(self) -> str:
        return " > ".join(_wrap(c) for c in self.children)


@dataclass
class Fallback:
    """Tries children in order; succeeds at the first child that succeeds."""

    children: list[Node]
    name: str = "fallback"

    def describe(self) -> str:
        return " | ".join(_wrap(c) for c in self.children)


@dataclass
class Retry:
    """Runs ``child`` up to ``attempts`` times until it succeeds."""

    child: Node
    attempts: int = 3
    name: str = "retry"

    def describe(self) -> str:
        return f"retry({self.child.describe()}, n={self.attempts})"


@dataclass
class RepeatUntil:
    """Runs ``child`` then ``until`` repeatedly (at most ``max_rounds``) until ``until`` succeeds."""

    child: Node
    until: Node
    max_rounds: int = 5
    name: str = "repeat_until"

    def describe(self) -> str:
        return f"repeat_until({self.child.describe()}, until={self.until.describe()}, max={self.max_rounds})"


Node = Leaf | Sequence | Fallback | Retry | RepeatUntil


def _wrap(node: Node) -> str:
    text = node.describe()
    return f"({text})" if isinstance(node, (Sequence, Fallback)) else text


@dataclass
class NodeResult:
    result: SkillResult
    steps: int = 0
    children: list[NodeResult] = field(default_factory=list)
