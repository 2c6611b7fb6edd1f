"""The learned rewards scored in the learner's process: one encoding batch for every env's frame of a step.

In an env worker a reward encodes one frame a step, between the physics and the render that leave the caches cold
(about 1.5 ms a 48 x 48 frame inside a step against 0.9 ms in a tight loop). Here the workers pay nothing and the
learner encodes the step's frames together: 19 against 34 % of a step's time. It does so while the workers wait
for their actions (``learner.late_rewards``: while they simulate the next step). On 2 cores four workers did not
collect faster for it (145 against 165 steps/s), eight did (237 against 197). Its one 2 h training run of the recipe
stalled at the grid's opening, as runs of the recipe can whatever their rewards' rounding, so it is off by default
(docs/lab/tile-rl.md, sessions 9, 20 and 21). Each env keeps its own episode (its
goal, the last score for ``difference``) in a :class:`TrackingReward` that shares the translator, so the numbers
are the env's own to float rounding (tests/test_batched_rewards.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.rewards.lfd.reward import TrackingReward


class TrackingBatch:
    """:class:`skillforge.reward.RewardBatch` for the tracking rewards of ``reward``'s config and translator."""

    def __init__(self, reward: TrackingReward, num_envs: int) -> None:
        self.demos = reward.demos
        self.episodes = [TrackingReward(reward.config, reward.name, demos=reward.demos) for _ in range(num_envs)]
        self.encodes = bool(reward.config.feature_weight)
        self._queue: list[tuple[str, int, Any, Any, int]] = []  # (kind, env, observation, context, step or horizon)

    def start(self, env: int, context_observation: Any, max_steps: int, first_observation: Any) -> None:
        self._queue.append(("start", env, first_observation, context_observation, max_steps))

    def score(self, env: int, observation: Any, step: int) -> None:
        self._queue.append(("score", env, observation, None, step))

    def flush(self) -> list[float]:
        queue, self._queue = self._queue, []
        if not queue:
            return []
        frames = np.stack([self.episodes[env].frame(obs) for _, env, obs, _, _ in queue])
        images = frames_to_tensor(frames, self.demos.device)
        features = self.demos.encode_batch(images) if self.encodes else [None] * len(queue)
        rewards: list[float] = []
        for (kind, env, observation, context, number), image, z in zip(queue, images, features, strict=True):
            episode = self.episodes[env]
            if kind == "start":
                episode.start_episode(context, number)
                episode.see(observation)
                episode.observe_start_image(image, z)
            else:
                episode.see(observation)
                rewards.append(episode.score_image(image, number, z))
        return rewards
