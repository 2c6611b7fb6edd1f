"""The reward interface: a reward plugin maps the task's named quantities to a scalar.

Tasks publish quantities (``distance``, ``success``, ``lift_height``...) in a dict each step; a
reward declares the ones it needs, so a mismatch fails when the run is built, not mid-episode.

A reward learned from video reads the robot's camera instead (:class:`ObservationReward`): the env shows it the
context's first observation when an episode starts and scores each step from the observation after it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

from skillforge.errors import ConfigError


class Reward(Protocol):
    requires: tuple[str, ...]  # names of task quantities the reward reads

    def __call__(self, quantities: dict[str, Any]) -> float: ...


@runtime_checkable
class ObservationReward(Protocol):
    """A reward computed from what the robot sees, as one learned from demonstration videos is.

    ``start_episode`` gets the context's first observation (what a translator needs to put the demonstrations
    into this episode's context) and the episode's length, once per episode; ``score`` then rates each step from
    the observation after it. ``step`` counts the episode's steps from 1, so a reward can follow the
    demonstrations in time.
    """

    requires: tuple[str, ...]

    def start_episode(self, first_observation: Any, max_steps: int) -> None: ...

    def score(self, quantities: dict[str, Any], observation: Any, step: int) -> float: ...


def start_reward_episode(reward: ObservationReward, context_observation: Any, max_steps: int,
                         quantities: Callable[[], dict[str, Any]], observation: Any) -> None:
    """An episode of ``reward`` starts: the context's first observation, then (if it asks) the start state, whose
    ``quantities`` are computed only then."""
    reward.start_episode(context_observation, max_steps)
    observe_start = getattr(reward, "observe_start", None)
    if observe_start is not None:
        observe_start(quantities(), observation)


def check_reward_fits(reward_name: str, reward: Reward, task_name: str, provided: tuple[str, ...]) -> None:
    missing = [name for name in reward.requires if name not in provided]
    if missing:
        raise ConfigError(
            f"reward '{reward_name}' needs {', '.join(missing)}, which task '{task_name}' does not provide "
            f"(it provides {', '.join(provided)}); choose another reward=NAME"
        )


class RewardBatch(Protocol):
    """Scores many envs' steps at once (:class:`ScoredInBatches`): ``start`` and ``score`` queue, ``flush`` computes
    every queued item in their order and returns the queued scores' rewards."""

    def start(self, env: int, context_observation: Any, max_steps: int, first_observation: Any) -> None: ...

    def score(self, env: int, observation: Any, step: int) -> None: ...

    def flush(self) -> list[float]: ...


@runtime_checkable
class ScoredInBatches(Protocol):
    """An :class:`ObservationReward` that a learner may compute in its own process, every env's frame of a step in
    one batch, instead of in each env worker (a learned reward's encoder is most of its cost; a batch of frames
    keeps its weights warm in the cache). The rewards must be those the env itself would give."""

    def batch_scorer(self, num_envs: int) -> RewardBatch: ...


class RewardInputs:
    """Stands in for a :class:`ScoredInBatches` reward in an env whose learner scores the frames itself: keeps what
    an episode's start gives the reward (the context's observation and the horizon), counts the steps it was asked
    to score (a step that ends on a fault asks none) and pays 0 for each."""

    def __init__(self, requires: tuple[str, ...] = ()) -> None:
        self.requires = requires
        self.context_observation: Any = None
        self.max_steps = 0
        self.scored = 0  # steps scored so far (the learner pays those)

    def start_episode(self, first_observation: Any, max_steps: int) -> None:
        self.context_observation, self.max_steps = first_observation, int(max_steps)

    def score(self, quantities: dict[str, Any], observation: Any, step: int) -> float:
        self.scored += 1
        return 0.0
