"""Env worker processes: each training env steps in its own process, so stepping uses every core.

gymnasium's ``AsyncVectorEnv`` with shared-memory observations; episodes reset in the step they end
(``AutoresetMode.SAME_STEP``), so the observation after a done is the next episode's first, which
is what rsl-rl's rollout storage expects. This module imports no torch: a worker unpickles
:class:`WorkerEnv` from here, and importing torch would cost each worker ~2 s and its memory.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

from skillforge.reward import RewardInputs

EXPERT_KEY = "expert_action"  # info key of the expert's action for the observation returned with it
CONTEXT_KEY = "reward_context"  # reset info of a learner-scored reward: (the context's observation, the horizon)
SCORED_STEP_KEY = "reward_step"  # step info of a learner-scored reward: the step to score, -1 for none


class ExpertLabels(gymnasium.Wrapper):
    """Adds the task's ``expert_action()`` for the state just observed to every reset and step info.

    The label belongs to the returned observation, so with same-step autoreset the label after a
    done is the new episode's. ``label(False)`` turns the (2 ms a step on the grasp task) labelling off.
    """

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.labelling = True

    def label(self, on: bool) -> None:
        self.labelling = bool(on)

    def _labelled(self, info: dict) -> dict:
        if self.labelling:
            info = {**info, EXPERT_KEY: self.env.unwrapped.expert_action()}
        return info

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._labelled(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._labelled(info)


class LearnerScoredReward(gymnasium.Wrapper):
    """The env's reward (a :class:`skillforge.reward.ScoredInBatches`) is paid by the learner, not here: the env
    pays 0 a step (:class:`skillforge.reward.RewardInputs`) and says in its infos what the learner needs to score
    the frames it returns: at a reset the context's observation and the horizon (``CONTEXT_KEY``), at a step the
    step's number, or -1 where the env did not score it (a fault, ``SCORED_STEP_KEY``)."""

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        task = env.unwrapped
        self.inputs = RewardInputs(getattr(task.reward_fn, "requires", ()))
        task.reward_fn = self.inputs

    def reward_context(self) -> tuple[Any, int]:
        """The current episode's context observation and horizon (a resumed run's learner asks after a restore)."""
        return self.inputs.context_observation, self.inputs.max_steps

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, CONTEXT_KEY: self.reward_context()}

    def step(self, action):
        scored = self.inputs.scored
        obs, reward, terminated, truncated, info = self.env.step(action)
        step = int(self.env.unwrapped.step_count) if self.inputs.scored > scored else -1
        return obs, reward, terminated, truncated, {**info, SCORED_STEP_KEY: step}


class Replayable(gymnasium.Wrapper):
    """Remembers how the current episode began (its seed, or the env's RNG state before the reset) and the actions
    since, so that a resumed run rebuilds the very same state: the physics is deterministic, so a reset from the
    same RNG state and the same actions replayed land where the interrupted run was. Plain data only: the
    snapshot goes into a ``weights_only`` checkpoint."""

    def __init__(self, env: gymnasium.Env, index: int) -> None:
        super().__init__(env)
        self.index = index
        self._start: dict[str, Any] = {}
        self._actions: list[list[float]] = []

    def reset(self, **kwargs):
        seed = kwargs.get("seed")
        rng = None if seed is not None or self.env.unwrapped._np_random is None else \
            self.env.unwrapped.np_random.bit_generator.state
        task = self.env.unwrapped
        self._start = {"seed": seed, "rng": rng,  # and what the task carries from episode to episode, if anything
                       "task": task.resume_state() if hasattr(task, "resume_state") else None}
        self._actions = []
        return self.env.reset(**kwargs)

    def step(self, action):
        self._actions.append([float(x) for x in np.asarray(action, dtype=np.float64).ravel()])
        return self.env.step(action)

    def snapshot(self) -> dict[str, Any]:
        return {"index": self.index, "start": dict(self._start), "actions": [list(a) for a in self._actions]}

    def restore(self, snapshots: dict[int, dict[str, Any]]):
        """Rebuild the episode of ``snapshots[self.index]``; returns its observation and info now."""
        mine = snapshots[self.index]
        start, shape = mine["start"], self.env.action_space.shape
        if start.get("task") is not None:
            self.env.unwrapped.restore_resume_state(start["task"])
        if start["seed"] is not None:
            obs, info = self.reset(seed=start["seed"])
        else:
            if start["rng"] is not None:
                self.env.unwrapped.np_random.bit_generator.state = start["rng"]
            obs, info = self.reset()
        for action in mine["actions"]:
            obs, _, _, _, info = self.step(np.asarray(action, dtype=np.float32).reshape(shape))
        return obs, info


@dataclass(frozen=True)
class WorkerEnv:
    """Builds env ``index`` in a worker process, with torch and OpenMP held to one thread there.

    torch's default threads and the software renderer fight for the cores (2-3x slower, measured).
    """

    factory: Callable[[int], gymnasium.Env]
    index: int
    expert_labels: bool = False
    learner_scored_reward: bool = False

    def __call__(self) -> gymnasium.Env:
        if multiprocessing.parent_process() is not None:  # not in the learner (gymnasium builds one env there)
            # Ctrl-C reaches the whole process group: the learner decides when to stop, and closes the workers
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            os.environ["OMP_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = "1"
            if "torch" in sys.modules:
                sys.modules["torch"].set_num_threads(1)
        env = self.factory(self.index)
        if self.learner_scored_reward:
            env = LearnerScoredReward(env)
        return Replayable(ExpertLabels(env) if self.expert_labels else env, self.index)


def make_vector_env(factory: Callable[[int], gymnasium.Env], indices: list[int], *, subprocess: bool = True,
                    start_method: str = "forkserver", expert_labels: bool = False,
                    learner_scored_reward: bool = False) -> gymnasium.vector.VectorEnv:
    """Envs ``indices`` of a run, each built by ``factory(i)`` in its own worker (or here if not ``subprocess``).

    ``expert_labels`` wraps each in :class:`ExpertLabels` (the task needs an ``expert_action()``),
    ``learner_scored_reward`` in :class:`LearnerScoredReward` (the learner scores the reward's frames).
    """
    fns = [WorkerEnv(factory, i, expert_labels, learner_scored_reward) for i in indices]
    if not subprocess:
        return SyncVectorEnv(fns, copy=False, autoreset_mode=AutoresetMode.SAME_STEP)
    return AsyncVectorEnv(fns, shared_memory=True, copy=False, context=start_method,
                          autoreset_mode=AutoresetMode.SAME_STEP)


