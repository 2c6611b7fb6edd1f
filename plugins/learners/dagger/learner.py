"""The ``dagger`` learner: imitation of the task's scripted expert from the policy's own observations."""

from __future__ import annotations

from typing import Any

from skillforge.capabilities import ExpertTask
from skillforge.errors import ConfigError
from skillforge.learner import LearnerContext
from skillforge.plugins.learners.dagger.config import DaggerConfig, check_config


class DaggerLearner:
    """Trains an actor by DAgger; the config and the task's expert are checked before a run directory exists."""

    def __init__(self, config: DaggerConfig) -> None:
        check_config(config)
        self.config = config

    def prepare(self, plugins, env) -> None:
        task = env.unwrapped
        if not isinstance(task, ExpertTask):
            raise ConfigError(f"learner=dagger imitates the task's expert, and task "
                              f"'{getattr(task, 'task_name', type(task).__name__)}' has none "
                              "(skillforge.capabilities.ExpertTask: expert_action() and expert_skill); "
                              "choose another learner=")
        if self.config.init:  # the policy must load and fit this actor before the run directory exists
            from skillforge.plugins.learners.policies.init import read_init
            from skillforge.plugins.learners.policies.observations import ObservationLayout

            read_init(self.config, ObservationLayout.from_space(env.observation_space),
                      int(env.action_space.shape[0]), "DAgger")

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        from skillforge.plugins.learners.dagger.training import DaggerTraining

        return DaggerTraining(self.config, ctx).run()
