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

import gymnasium
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

EXPERT_KEY = "expert_action"  # info key of the expert's action for the observation returned with it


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


@dataclass(frozen=True)
class WorkerEnv:
    """Builds env ``index`` in a worker process, with torch and OpenMP held to one thread there.

    torch's default threads and the software renderer fight for the cores (2-3x slower, measured).
    """

    factory: Callable[[int], gymnasium.Env]
    index: int
    expert_labels: bool = False

    def __call__(self) -> gymnasium.Env:
        if multiprocessing.parent_process() is not None:  # not in the learner (gymnasium builds one env there)
            # Ctrl-C reaches the whole process group: the learner decides when to stop, and closes the workers
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            os.environ["OMP_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = "1"
            if "torch" in sys.modules:
                sys.modules["torch"].set_num_threads(1)
        env = self.factory(self.index)
        return ExpertLabels(env) if self.expert_labels else env


def make_vector_env(factory: Callable[[int], gymnasium.Env], indices: list[int], *, subprocess: bool = True,
                    start_method: str = "forkserver", expert_labels: bool = False) -> gymnasium.vector.VectorEnv:
    """Envs ``indices`` of a run, each built by ``factory(i)`` in its own worker (or here if not ``subprocess``).

    ``expert_labels`` wraps each in :class:`ExpertLabels` (the task needs an ``expert_action()``).
    """
    fns = [WorkerEnv(factory, i, expert_labels) for i in indices]
    if not subprocess:
        return SyncVectorEnv(fns, copy=False, autoreset_mode=AutoresetMode.SAME_STEP)
    return AsyncVectorEnv(fns, shared_memory=True, copy=False, context=start_method,
                          autoreset_mode=AutoresetMode.SAME_STEP)


