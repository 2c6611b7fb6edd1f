"""The ``scripted`` learner: no training, the task's own IK expert acts (proves a pipeline end to end)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from skillforge.capabilities import ExpertTask
from skillforge.errors import ConfigError
from skillforge.hooks import hookimpl
from skillforge.learner import LearnerContext
from skillforge.tracing.events import SkillEnd, SkillStart


@dataclass(kw_only=True)
class ScriptedConfig:
    episodes: int | None = field(default=None, metadata={"help": "episodes to run (default: run.episodes)"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar on stderr"})


class ScriptedLearner:
    """Runs the task's ``expert_action()`` for a number of episodes; each episode is one skill span."""

    def __init__(self, config: ScriptedConfig) -> None:
        self.config = config

    def prepare(self, plugins, env) -> None:
        task = env.unwrapped
        if not isinstance(task, ExpertTask):
            raise ConfigError(f"task '{getattr(task, 'task_name', type(task).__name__)}' has no scripted expert "
                              "(skillforge.capabilities.ExpertTask: expert_action() and expert_skill); the scripted "
                              "learner needs one, choose another learner=")

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        env, task = ctx.env, ctx.env.unwrapped
        episodes = self.config.episodes or ctx.config.run.episodes
        skill = task.expert_skill
        for episode in tqdm(range(episodes), desc="episodes", disable=not self.config.progress, unit="ep"):
            env.reset(seed=ctx.seed + episode)
            ctx.run.hooks.skill_start(ctx.run, SkillStart(skill=skill, path=f"ep{episode}/{skill}",
                                                          global_step=env.global_step))
            steps, done, info = 0, False, {}
            while not done:
                _, _, terminated, truncated, info = env.step(task.expert_action())
                steps += 1
                done = terminated or truncated
            outcome = "success" if info.get("success") else "timeout"
            ctx.run.hooks.skill_end(ctx.run, SkillEnd(
                skill=skill, path=f"ep{episode}/{skill}", global_step=env.global_step, outcome=outcome,
                reason="goal reached" if outcome == "success" else f"not reached in {steps} steps",
                duration_steps=steps, duration_s=steps * task.control_dt))
        return {}


@hookimpl
def skillforge_register_learners(registrar) -> None:
    registrar.add("scripted", ScriptedLearner, ScriptedConfig, "no training: the task's IK expert acts")
