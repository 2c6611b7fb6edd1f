"""The learner interface: the one door between a run and whatever trains or acts in it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium

from skillforge.config import ResolvedConfig
from skillforge.env_factory import EnvFactory
from skillforge.runs import RunContext


@dataclass(kw_only=True)
class LearnerContext:
    """What a learner gets: the run, its config, a traced env and a way to make more envs."""

    run: RunContext
    config: ResolvedConfig
    env: gymnasium.Env  # env 0, traced
    make_env: Callable[[int], gymnasium.Env]  # index -> a fresh, untraced env (index 0 is ``env``)
    env_factory: EnvFactory  # picklable: builds the same env in a worker process
    seed: int


class Learner(Protocol):
    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        """Train or act; returns numbers for ``summary.json`` (the core adds run-level fields)."""
        ...
