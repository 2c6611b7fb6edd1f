"""A gymnasium wrapper that turns env resets and steps into tracing hook calls and episode metrics."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from skillforge.runs import RunContext
from skillforge.tracing.events import EpisodeEnd, EpisodeStart, StepRecord


class TracedEnv(gymnasium.Wrapper):
    """Emits episode and step hooks for a :class:`skillforge.env.RobotTaskEnv` and logs episode metrics."""

    def __init__(self, env: gymnasium.Env, run: RunContext, auto_end: bool = True) -> None:
        """``auto_end=False`` leaves ending episodes to the caller (composed skills outlive ``terminated``)."""
        super().__init__(env)
        self.run = run
        self.auto_end = auto_end
        self.success_key = "success"  # the quantity traced as each step's success (a skills run may judge another)
        self.criterion = ""  # what judges an episode's success, when not the task's own check
        self.episode_label = ""  # what the next episode is, for the trace (an evaluation's case and seed)
        self.episode = -1
        self.global_step = 0
        self._return = 0.0
        self._length = 0
        self._open = False
        self.episodes: list[dict[str, Any]] = []  # one row per finished episode

    def reset(self, **kwargs: Any):
        if self._open:  # an episode abandoned mid-way still ends in the trace
            self.end_episode(success=False)
        obs, info = self.env.reset(**kwargs)
        self.episode += 1
        self._return, self._length, self._open = 0.0, 0, True
        task = self.env.unwrapped
        self.run.hooks.episode_start(self.run, EpisodeStart(
            episode=self.episode, global_step=self.global_step, model=task.model, data=task.data,
            traced_bodies=task.traced_bodies, images=dict(task.last_images), info=dict(info),
            control_dt=float(getattr(task, "control_dt", 0.0) or 0.0), label=self.episode_label,
            viewpoint=getattr(task, "trace_viewpoint", None)))
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.record_step(action, float(reward), bool(terminated), bool(truncated), info)
        if (terminated or truncated) and self.auto_end:
            self.end_episode(success=bool(info.get("success", False)))
        return obs, reward, terminated, truncated, info

    def record_step(self, action, reward: float, terminated: bool, truncated: bool, info: dict[str, Any],
                    action_names: tuple[str, ...] | None = None) -> None:
        """Count and trace one step; also used for skill control steps that bypass ``env.step`` (which name
        their own ``action_names``: a control period's action is a target, not the policy's)."""
        task = self.env.unwrapped
        quantities = info.get("quantities") or {}
        success = quantities.get(self.success_key, info.get("success", False)) if self.success_key != "success" \
            else info.get("success", False)
        state_names = tuple(getattr(task, "robot_state_names", ()) or ())
        self.run.hooks.step(self.run, StepRecord(
            episode=self.episode, step=self._length, global_step=self.global_step, model=task.model,
            data=task.data, traced_bodies=task.traced_bodies, action=np.asarray(action, dtype=float),
            reward=reward, success=bool(success), terminated=terminated,
            truncated=truncated, images=dict(task.last_images), info=info,
            action_names=tuple(action_names if action_names is not None else getattr(task, "action_names", ())),
            state_names=state_names, state=task.robot_state() if state_names else None))
        self.global_step += 1
        self._length += 1
        self._return += reward

    def end_episode(self, success: bool) -> None:
        row = {"episode": self.episode, "return": self._return, "length": self._length, "success": success}
        self.episodes.append(row)
        self.run.log_metrics(row)
        self.run.hooks.episode_end(self.run, EpisodeEnd(
            episode=self.episode, global_step=self.global_step, episode_return=self._return,
            length=self._length, success=success, criterion=self.criterion))
        self._open = False

    def close(self) -> None:
        if self._open:
            self.end_episode(success=False)
        super().close()
