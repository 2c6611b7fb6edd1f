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
    with_reward: bool = True  # False: the task's own default reward, the run's reward plugin not built

    def __call__(self, index: int = 0) -> gymnasium.Env:
        from skillforge.config import compose

        resolved = compose(self.loaded_plugins().registry, list(self.overrides), base_config=self.config,
                           need_learner=False)
        return build_env(resolved, with_reward=self.with_reward)

    def loaded_plugins(self) -> Plugins:
        """The plugins this factory builds with: the ones it was given, or this process's own, loaded once."""
        if self.plugins is None:
            from skillforge.plugin_manager import load_plugins

            object.__setattr__(self, "plugins", load_plugins())
        return self.plugins  # type: ignore[return-value]

    def with_overrides(self, *overrides: str) -> EnvFactory:
        return EnvFactory(self.config, (*self.overrides, *overrides), self.plugins, self.with_reward)

    def success_only(self) -> EnvFactory:
        """This factory without the run's reward plugin: for episodes that read the task's success flag alone (an
        evaluation's untraced trials), where a reward learned from video would translate every demonstration
        into each new context for nothing. The task, robot, observations and physics are the same."""
        return EnvFactory(self.config, self.overrides, self.plugins, with_reward=False)

    def __getstate__(self) -> dict[str, Any]:
        return {"config": self.config, "overrides": self.overrides, "with_reward": self.with_reward}

    def __setstate__(self, state: dict[str, Any]) -> None:
        object.__setattr__(self, "config", state["config"])
        object.__setattr__(self, "overrides", state["overrides"])
        object.__setattr__(self, "plugins", None)
        object.__setattr__(self, "with_reward", state.get("with_reward", True))


def build_env(resolved: ResolvedConfig, with_reward: bool = True) -> gymnasium.Env:
    """The task env of a resolved config, with its robot and reward built from their own sections
    (``with_reward=False``: no reward plugin, the task's own default reward)."""
    specs = resolved.specs
    robot = specs["robot"].factory(resolved.robot)
    built = with_reward and specs["reward"] is not None
    reward = specs["reward"].factory(resolved.reward) if built else None
    return specs["task"].factory(resolved.task, robot=robot, reward=reward,
                                 reward_name=(resolved.selection["reward"] or "") if built else "")
