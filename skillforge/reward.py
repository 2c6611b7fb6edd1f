"""The reward interface: a reward plugin maps the task's named quantities to a scalar.

Tasks publish quantities (``distance``, ``success``, ``lift_height``...) in a dict each step; a
reward declares the ones it needs, so a mismatch fails when the run is built, not mid-episode.
"""

from __future__ import annotations

from typing import Any, Protocol

from skillforge.errors import ConfigError


class Reward(Protocol):
    requires: tuple[str, ...]  # names of task quantities the reward reads

    def __call__(self, quantities: dict[str, Any]) -> float: ...


def check_reward_fits(reward_name: str, reward: Reward, task_name: str, provided: tuple[str, ...]) -> None:
    missing = [name for name in reward.requires if name not in provided]
    if missing:
        raise ConfigError(
            f"reward '{reward_name}' needs {', '.join(missing)}, which task '{task_name}' does not provide "
            f"(it provides {', '.join(provided)}); choose another reward=NAME"
        )
