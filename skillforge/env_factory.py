"""A picklable recipe for a run's env, so worker processes can build their own copies."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium


@dataclass(frozen=True)
class EnvFactory:
    """Builds the task env of a resolved config (as a dict) in any process, through the registry."""

    config: dict[str, Any]
    overrides: tuple[str, ...] = field(default=())

    def __call__(self, index: int = 0) -> gymnasium.Env:
        from skillforge.config import compose
        from skillforge.plugin_manager import default_registry

        _, registry = default_registry()
        resolved = compose(registry, list(self.overrides), base_config=self.config, need_learner=False)
        return build_env(resolved)

    def with_overrides(self, *overrides: str) -> EnvFactory:
        return EnvFactory(self.config, (*self.overrides, *overrides))


def build_env(resolved) -> gymnasium.Env:
    """The task env of a resolved config, with its robot and reward built from their own sections."""
    specs = resolved.specs
    robot = specs["robot"].factory(resolved.robot)
    reward = specs["reward"].factory(resolved.reward) if specs["reward"] else None
    return specs["task"].factory(resolved.task, robot=robot, reward=reward,
                                 reward_name=resolved.selection["reward"] or "")
