"""The ``skills`` learner: runs a skill composition (``skills=EXPR`` or a YAML file) each episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from skillforge.errors import ConfigError
from skillforge.hooks import hookimpl
from skillforge.learner import LearnerContext
from skillforge.skills.executor import SkillExecutor
from skillforge.skills.parser import parse_skills


@dataclass(kw_only=True)
class SkillsConfig:
    skills: str = field(default="", metadata={"help": "skill expression or YAML file, e.g. 'move_to(above=nearest) > "
                                                      "close_gripper > lift(0.2)'"})
    success: str = field(default="task", metadata={
        "help": "what makes an episode a success: task (its own check), composition (the root skill "
                "succeeded), or the name of a task quantity that must be truthy (e.g. in_bin)"})
    episodes: int | None = field(default=None, metadata={"help": "episodes to run (default: run.episodes)"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar on stderr"})


class SkillsLearner:
    """No training: executes the composition; an episode succeeds when the task says so at the end."""

    def __init__(self, config: SkillsConfig) -> None:
        from skillforge.plugin_manager import default_registry

        if not config.skills.strip():
            raise ConfigError("learner=skills needs skills=EXPRESSION (e.g. skills='move_to(above=nearest) > "
                              "close_gripper > lift(0.2)') or skills=FILE.yaml")
        self.config = config
        self.tree = parse_skills(config.skills, default_registry()[1])  # errors before anything runs

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        env = ctx.env
        env.auto_end = False  # a composition may go on after the task's own episode ended
        episodes = self.config.episodes or ctx.config.run.episodes
        outcomes = []
        for episode in tqdm(range(episodes), desc="episodes", disable=not self.config.progress, unit="ep"):
            env.reset(seed=ctx.seed + episode)
            executor = SkillExecutor(env, ctx.run)
            result = executor.run(self.tree, path=f"ep{episode}")
            success = self._judge(executor.task.quantities(), result.result.ok)
            outcomes.append(result.result.outcome.value)
            env.end_episode(success=success)
        return {"skills": self.tree.describe(), "composition_outcomes": outcomes}

    def _judge(self, quantities: dict[str, Any], composition_ok: bool) -> bool:
        key = self.config.success
        if key == "composition":
            return composition_ok
        if key == "task":
            return composition_ok and bool(quantities["success"])
        if key not in quantities:
            raise ConfigError(f"learner.success={key}: the task has no such quantity; it has "
                              f"{', '.join(quantities)}, or use task / composition")
        return composition_ok and bool(quantities[key])


@hookimpl
def skillforge_register_learners(registrar) -> None:
    registrar.add("skills", SkillsLearner, SkillsConfig, "no training: run a composition of skills each episode")
