"""What a skill is: a typed unit of behaviour with a start condition, a step, a termination, an outcome."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from skillforge.fields import valid

if TYPE_CHECKING:
    from skillforge.plugin_manager import Plugins
    from skillforge.skills.executor import SkillExecutor


class Outcome(StrEnum):
    SUCCESS = "success"
    FAILURE = "failure"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class SkillResult:
    outcome: Outcome
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.outcome is Outcome.SUCCESS


@dataclass(kw_only=True)
class SkillConfig:
    """Fields every skill config has; skills subclass it."""

    max_steps: int = field(default=60, metadata=valid("control steps before the skill times out", at_least=1))


class Skill:
    """A primitive skill. Subclasses implement ``step`` and ``finished``; ``check_start`` is optional.

    The executor calls ``check_start`` once, then ``step`` and ``finished`` alternately until a
    result comes back or ``max_steps`` runs out (a timeout).
    """

    name: ClassVar[str] = "skill"

    def __init__(self, config: SkillConfig) -> None:
        self.config = config

    def params(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self.config)

    def prepare(self, plugins: Plugins) -> None:
        """Called once when the skill is built from an expression, before any run starts: load what it needs
        (a policy, say) here, so a mistake fails before a run directory exists."""

    def check_start(self, ex: SkillExecutor) -> str | None:
        """None when the skill can start; otherwise why not (the skill then fails without acting)."""
        return None

    def begin(self, ex: SkillExecutor) -> None:
        """Called once after a successful start check, before the first step."""

    def step(self, ex: SkillExecutor) -> None:
        raise NotImplementedError

    def finished(self, ex: SkillExecutor) -> SkillResult | None:
        """A result once the skill has ended, else None."""
        raise NotImplementedError

    def describe(self) -> str:
        """The skill as it would be written in an expression (parameters that differ from defaults)."""
        defaults = type(self.config)()
        args = ", ".join(f"{k}={v}" for k, v in self.params().items() if getattr(defaults, k) != v)
        return f"{self.name}({args})" if args else self.name


def as_vector(value: Any, length: int, what: str) -> np.ndarray:
    """A config value (list/tuple) as a float vector of ``length``, with a clear error otherwise."""
    from skillforge.errors import SkillError

    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise SkillError(f"{what} must be {length} finite numbers, got {value!r}")
    return array
