"""A picklable recipe for a run's env, so worker processes can build their own copies."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium

if TYPE_CHECKING:
    from skillforge.config import ResolvedConfig
    from skillforge.plugin_manager import Plugins


@dataclass(frozen=True)
class EnvFactory:
    """Builds the task env of a resolved config (as a dict) in any process, through that process's plugins.

    A worker process has no plugins of its own: the factory loads them once there (``plugins`` is not
    pickled) and keeps them for the next env.
    """

    config: dict[str, Any]
    overrides: tuple[str, ...] = field(default=())
    plugins: Plugins | None = field(default=None, compare=False, repr=False)

    def __call__(self, index: int = 0) -> gymnasium.Env:
        from skillforge.config import compose

        resolved = compose(self.loaded_plugins().registry, list(self.overrides), base_config=self.config,
                           need_learner=False)
        return build_env(resolved)

    def loaded_plugins(self) -> Plugins:
        """The plugins this factory builds with: the ones it was given, or this process's own, loaded once."""
        if self.plugins is None:
            from skillforge.plugin_manager import load_plugins

            object.__setattr__(self, "plugins", load_plugins())
        return self.plugins  # type: ignore[return-value]

    def with_overrides(self, *overrides: str) -> EnvFactory:
        return EnvFactory(self.config, (*self.overrides, *overrides), self.plugins)

    def __getstate__(self) -> dict[str, Any]:
        return {"config": self.config, "overrides": self.overrides}

    def __setstate__(self, state: dict[str, Any]) -> None:
        object.__setattr__(self, "config", state["config"])
        object.__setattr__(self, "overrides", state["overrides"])
        object.__setattr__(self, "plugins", None)


def build_env(resolved: ResolvedConfig) -> gymnasium.Env:
    """The task env of a resolved config, with its robot and reward built from their own sections."""
    specs = resolved.specs
    robot = specs["robot"].factory(resolved.robot)
    reward = specs["reward"].factory(resolved.reward) if specs["reward"] else None
    return specs["task"].factory(resolved.task, robot=robot, reward=reward,
                                 reward_name=resolved.selection["reward"] or "")
