"""Training envs in worker processes, seen by rsl-rl as one ``VecEnv``.

The envs come from :func:`skillforge.plugins.learners.policies.workers.make_vector_env` (one process
each); this module turns their numpy batches into the TensorDicts, done flags and time-outs of
rsl-rl's env contract and counts finished episodes for the metrics.

With ``late_rewards`` the learner scores a step's frames while the workers simulate the next one
(``step_async``, the scoring, ``step_wait``), and hands each step's rewards over one step late through
``on_late_rewards`` (PPO adds them to its storage before its returns: ``plugins/learners/ppo/runner.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from skillforge.plugins.learners.policies.observations import ObservationLayout
from skillforge.plugins.learners.policies.workers import CONTEXT_KEY, EXPERT_KEY, SCORED_STEP_KEY
from skillforge.reward import RewardBatch

SUCCESS_KEY = "/episode/success_rate"  # extras["log"] key: rsl-rl writes "/"-keys to TensorBoard as they are


@dataclass
class EpisodeStats:
    """Episodes finished since the last ``drain``: count, successes, return and length sums, and how many ended on
    a fault (a non-finite action, diverged physics: ``info["fault"]``)."""

    values: np.ndarray = field(default_factory=lambda: np.zeros(5))

    def add(self, returns: np.ndarray, lengths: np.ndarray, successes: np.ndarray, faults: int = 0) -> None:
        self.values += (len(returns), float(np.sum(successes)), float(np.sum(returns)), float(np.sum(lengths)),
                        faults)

    def drain(self) -> np.ndarray:
        values, self.values = self.values, np.zeros(5)
        return values


def summarize(values: np.ndarray) -> dict[str, float | int]:
    """Episode count and the success rate, mean return and mean length of ``EpisodeStats`` values."""
    n = int(values[0])
    if n == 0:
        return {"episodes": 0, "success_rate": float("nan"), "mean_reward": float("nan"),
                "mean_episode_length": float("nan"), "faults": 0}
    return {"episodes": n, "success_rate": float(values[1] / n), "mean_reward": float(values[2] / n),
            "mean_episode_length": float(values[3] / n), "faults": int(values[4])}


@dataclass
class _Unsettled:
    """A step whose frames are queued in the reward batch but not scored yet, and the episodes it ended (their
    returns so far, lengths, successes and faults wait for their last reward)."""

    scored: list[int]
    ended: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    successes: np.ndarray
    faults: int


class TrainingEnvs(VecEnv):
    """A gymnasium vector env as rsl-rl's ``VecEnv``: TensorDict observations, done flags, time-outs."""

    def __init__(self, envs: gymnasium.vector.VectorEnv, layout: ObservationLayout, seeds: list[int],
                 max_episode_length: int, device: str = "cpu", reward_batch: RewardBatch | None = None,
                 late_rewards: bool = False) -> None:
        self.envs = envs
        self.layout = layout
        self.num_envs = envs.num_envs
        self.action_shape = envs.single_action_space.shape
        self.num_actions = int(np.prod(self.action_shape))
        self.max_episode_length = max_episode_length
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.device = device
        self.cfg: dict[str, Any] = {}
        self.stats = EpisodeStats()
        self._returns = np.zeros(self.num_envs)
        self.reward_batch = reward_batch  # the envs' reward, scored here (workers built with learner_scored_reward)
        if late_rewards and reward_batch is None:
            raise ValueError("late_rewards needs a reward_batch: learner.late_rewards=true goes with "
                             "learner.batch_rewards=true and a reward learned from video")
        self.late_rewards = late_rewards
        self.on_late_rewards: Callable[[torch.Tensor], None] | None = None  # each step's rewards, a step late
        self._unsettled: _Unsettled | None = None
        obs, info = envs.reset(seed=seeds)
        if reward_batch is not None:
            for e in range(self.num_envs):
                reward_batch.start(e, *info[CONTEXT_KEY][e], _one(obs, e))
            reward_batch.flush()
        self._take(obs, info)

    def _take(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        """The observation batch (shared-memory views: copied by the conversion) and its expert labels."""
        self._obs = self.layout.to_tensordict(obs, self.device)
        self.numpy_obs = obs  # views, valid until the next step: copy what is kept
        labels = info.get(EXPERT_KEY)
        self.expert_actions = None if labels is None else np.asarray(labels, np.float32).reshape(self.num_envs, -1)

    def label_with_expert(self, on: bool) -> None:
        """Start or stop the workers' expert labelling (the envs must be built with ``expert_labels``)."""
        self.envs.call("label", on)
        if not on:
            self.expert_actions = None

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        batch = actions.detach().to("cpu", torch.float32).numpy().reshape(self.num_envs, *self.action_shape)
        if self.late_rewards and hasattr(self.envs, "step_async"):
            self.envs.step_async(batch)
            self.settle()  # the last step's frames, scored while the workers simulate this one
            obs, rewards, terminated, truncated, info = self.envs.step_wait()
        else:
            self.settle()
            obs, rewards, terminated, truncated, info = self.envs.step(batch)
        done = terminated | truncated
        scored: list[int] = []
        if self.reward_batch is not None:
            scored = self._queue_scores(obs, done, info, keep=self.late_rewards)
            if not self.late_rewards:
                rewards = rewards + self._flush(scored)
        self.episode_length_buf += 1
        self._returns += rewards
        extras: dict[str, Any] = {"time_outs": torch.from_numpy(truncated & ~terminated).to(self.device)}
        ended = (self._returns[done].copy(), self.episode_length_buf.numpy()[done].copy(),
                 _final_success(info, terminated)[done], _faults(info, done))
        if done.any():
            extras["log"] = {SUCCESS_KEY: torch.as_tensor(ended[2], dtype=torch.float32)}
            self._returns[done] = 0.0
            self.episode_length_buf[torch.from_numpy(done)] = 0
        if self.late_rewards:
            self._unsettled = _Unsettled(scored, done, *ended)
        elif done.any():
            self.stats.add(*ended)
        self._take(obs, info)
        rewards_t = torch.as_tensor(rewards, dtype=torch.float32, device=self.device)
        return self._obs, rewards_t, torch.from_numpy(done).to(self.device, torch.long), extras

    def settle(self) -> None:
        """``late_rewards``: score the last step's queued frames and hand their rewards to ``on_late_rewards``,
        to the running returns, and to the episodes that step ended. PPO calls it before its returns, so that a
        rollout's last step is paid too; nothing to do otherwise."""
        unsettled, self._unsettled = self._unsettled, None
        if unsettled is None:
            return
        late = self._flush(unsettled.scored)
        ended = unsettled.ended
        self._returns[~ended] += late[~ended]
        if ended.any():
            self.stats.add(unsettled.returns + late[ended], unsettled.lengths, unsettled.successes, unsettled.faults)
        if self.on_late_rewards is not None:
            self.on_late_rewards(torch.as_tensor(late, dtype=torch.float32, device=self.device))

    def _flush(self, scored: list[int]) -> np.ndarray:
        """Every env's reward of the queued step: the batch's scores where an env was scored, 0 elsewhere."""
        rewards = np.zeros(self.num_envs)
        rewards[scored] = self.reward_batch.flush()
        return rewards

    def _queue_scores(self, obs: dict[str, np.ndarray], done: np.ndarray, info: dict[str, Any],
                      keep: bool) -> list[int]:
        """Queue the step's frames in ``reward_batch``: each env's frame after its action (an ended episode's last
        one), then the next episode's start where one ended. ``keep`` copies the frames out of the shared memory
        the workers write the next step into. The envs scored, in order."""
        final = info.get("final_info", {})
        scored: list[int] = []
        for e in range(self.num_envs):
            current = _one(obs, e, copy=keep)
            if done[e]:
                step, observation = int(final[SCORED_STEP_KEY][e]), info["final_obs"][e]
            else:
                step, observation = int(info[SCORED_STEP_KEY][e]), current
            if step >= 0:
                self.reward_batch.score(e, observation, step)
                scored.append(e)
            if done[e]:
                self.reward_batch.start(e, *info[CONTEXT_KEY][e], current)
        return scored

    def state(self) -> dict[str, Any]:
        """What a resume needs to continue these envs exactly: each worker's episode so far (``Replayable``),
        the running returns and lengths, and the episode statistics not yet drained. Plain data."""
        assert self._unsettled is None, "settle() the last step's rewards before saving the envs' state"
        return {"workers": [dict(s) for s in self.envs.call("snapshot")], "returns": self._returns.tolist(),
                "lengths": self.episode_length_buf.tolist(), "stats": self.stats.values.tolist()}

    def restore(self, state: dict[str, Any]) -> None:
        """Put every worker back where ``state`` was (by replaying its episode) and the counters with it."""
        snapshots = {int(s["index"]): s for s in state["workers"]}
        results = self.envs.call("restore", snapshots)
        obs = {key: np.stack([np.asarray(r[0][key]) for r in results]) for key in results[0][0]}
        info: dict[str, Any] = {}
        if EXPERT_KEY in results[0][1]:
            info[EXPERT_KEY] = np.stack([np.asarray(r[1][EXPERT_KEY]) for r in results])
        self._take(obs, info)
        if self.reward_batch is not None:  # each episode goes on from its frame now, as in its worker
            for e, context in enumerate(self.envs.call("reward_context")):
                self.reward_batch.start(e, *context, _one(obs, e))
            self.reward_batch.flush()
        self._returns = np.asarray(state["returns"], dtype=np.float64)
        self.episode_length_buf = torch.as_tensor(state["lengths"], dtype=torch.long)
        self.stats.values = np.asarray(state["stats"], dtype=np.float64)

    def close(self, terminate: bool = False) -> None:
        """``terminate`` kills the workers instead of waiting for a step they may be in."""
        self.envs.close(terminate=terminate)


def _one(obs: dict[str, np.ndarray], env: int, copy: bool = False) -> dict[str, np.ndarray]:
    """Env ``env``'s observation of a batch (views a reward reads at once, or ``copy``: its own arrays)."""
    return {key: np.array(value[env]) if copy else value[env] for key, value in obs.items()}


def _faults(info: dict[str, Any], done: np.ndarray) -> int:
    """How many of the episodes that just ended were ended by a fault (a non-empty ``info["fault"]``)."""
    final = info.get("final_info", {})
    if "fault" not in final:
        return 0
    return int(sum(bool(f) for f, d in zip(np.asarray(final["fault"], dtype=object), done, strict=True) if d))


def _final_success(info: dict[str, Any], terminated: np.ndarray) -> np.ndarray:
    """Per env, ``info["success"]`` of the step that ended its episode (a termination if the task has none)."""
    final = info.get("final_info", {})
    if "success" in final:
        return np.asarray(final["success"], dtype=bool) & np.asarray(final.get("_success", True), dtype=bool)
    return np.asarray(terminated, dtype=bool)
