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


CONDITION_OPS = {"<": float.__lt__, "<=": float.__le__, ">": float.__gt__, ">=": float.__ge__, "==": float.__eq__}


@dataclass
class Condition:
    """A test of a task quantity: ``in_bin`` (truthy) or ``distance<0.01`` (compared with a number)."""

    quantity: str
    op: str | None = None
    threshold: float | None = None
    name: str = "condition"

    def holds(self, quantities: dict) -> bool:
        value = quantities[self.quantity]
        if self.op is None:
            return bool(value)
        return CONDITION_OPS[self.op](float(value), float(self.threshold))  # type: ignore[arg-type]

    def describe(self) -> str:
        return self.quantity if self.op is None else f"{self.quantity}{self.op}{self.threshold:g}"


@dataclass
class RepeatUntil:
    """Runs ``child`` then checks ``until`` (a skill that must succeed, or a :class:`Condition` on a task
    quantity), at most ``max_rounds`` times, until it holds."""

    child: Node
    until: Node | Condition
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
