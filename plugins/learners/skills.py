"""The ``skills`` learner: runs a skill composition (``skills=EXPR`` or a YAML file) each episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from skillforge.capabilities import SkillControl
from skillforge.errors import ConfigError
from skillforge.hooks import hookimpl
from skillforge.learner import LearnerContext
from skillforge.skills.executor import SkillExecutor
from skillforge.skills.parser import parse_skills


@dataclass(kw_only=True)
class SkillsConfig:
    skills: str = field(default="", metadata={"help": "skill expression or YAML file, e.g. 'move_to(above=nearest) > "
                                                      "close_gripper > lift(0.2)'"})
    success: str = field(default="both", metadata={
        "help": "what makes an episode a success, judged when the composition ends: both (the composition "
                "succeeded and the task says success), task (the task's own success check alone), composition (the "
                "root skill succeeded), or the name of a task quantity that must be truthy (e.g. in_bin)"})
    episodes: int | None = field(default=None, metadata={"help": "episodes to run (default: run.episodes)"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar on stderr"})


class SkillsLearner:
    """No training: executes the composition each episode; the episode ends when the composition does."""

    def __init__(self, config: SkillsConfig) -> None:
        if not config.skills.strip():
            raise ConfigError("learner=skills needs skills=EXPRESSION (e.g. skills='move_to(above=nearest) > "
                              "close_gripper > lift(0.2)') or skills=FILE.yaml")
        self.config = config

    def prepare(self, plugins, env) -> None:
        """Parse the composition (every skill built and checked) before a run directory exists."""
        if not isinstance(env.unwrapped, SkillControl):
            raise ConfigError(f"task '{env.unwrapped.task_name}' has no skill control surface "
                              "(skillforge.capabilities.SkillControl); learner=skills cannot drive it")
        self.tree = parse_skills(self.config.skills, plugins)

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        env = ctx.env
        env.auto_end = False  # a composition may go on after the task's own episode ended
        if self.config.success not in ("both", "task", "composition"):  # a quantity: trace it as each step's success
            env.success_key = env.criterion = self.config.success
        elif self.config.success != "task":
            env.criterion = {"both": "the composition and the task", "composition": "the composition"}[self.config.success]
        episodes = self.config.episodes or ctx.config.run.episodes
        outcomes = []
        for episode in tqdm(range(episodes), desc="episodes", disable=not self.config.progress, unit="ep"):
            env.reset(seed=ctx.seed + episode)
            executor = SkillExecutor(env, ctx.run)
            result = executor.run(self.tree, path=f"ep{episode}")
            task = executor.task  # the state the composition left, as its last step or control period saw it
            success = self._judge(task.last_quantities or task.quantities(), result.result.ok)
            outcomes.append(result.result.outcome.value)
            env.end_episode(success=success)
        return {"skills": self.tree.describe(), "composition_outcomes": outcomes}

    def _judge(self, quantities: dict[str, Any], composition_ok: bool) -> bool:
        key = self.config.success
        if key == "composition":
            return composition_ok
        if key == "both":
            return composition_ok and bool(quantities["success"])
        if key == "task":
            return bool(quantities["success"])
        if key not in quantities:
            raise ConfigError(f"learner.success={key}: the task has no such quantity; it has "
                              f"{', '.join(quantities)}, or use both / task / composition")
        return bool(quantities[key])


@hookimpl
def skillforge_register_learners(registrar) -> None:
    registrar.add("skills", SkillsLearner, SkillsConfig, "no training: run a composition of skills each episode",
                  shorthands={"skills": "skills"})
