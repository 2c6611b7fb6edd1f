"""One ppo training session: rsl-rl's runner inside the shared session (``policies.session``).

Each iteration ends in :meth:`PPOTraining.on_iteration`, called from inside rsl-rl's ``learn()``.
"""

from __future__ import annotations

import copy
import math
import sys
from typing import Any

import torch

from skillforge.learner import LearnerContext
from skillforge.plugins.learners.policies.session import TrainingSession
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
from skillforge.plugins.learners.ppo.anchor import attach_anchor, rename_anchor_loss
from skillforge.plugins.learners.ppo.config import PPOConfig
from skillforge.plugins.learners.ppo.learner import build_train_cfg
from skillforge.plugins.learners.ppo.runner import IterationReport, SkillforgeRunner


class PPOTraining(TrainingSession):
    learner_name = "ppo"

    def __init__(self, config: PPOConfig, ctx: LearnerContext) -> None:
        super().__init__(config, ctx)
        self.config: PPOConfig = config
        self.train_cfg = build_train_cfg(config, self.layout, self.num_actions)
        self.runner: SkillforgeRunner | None = None
        self.init_state = None
        resuming = self.read_resume() is not None
        if config.init and (not resuming or config.anchor_weight > 0):  # a resumed anchor is the initial actor
            from skillforge.plugins.learners.policies.init import read_init

            self.init_state = read_init(config, self.layout, self.num_actions, "PPO")

    @property
    def actor(self) -> torch.nn.Module:
        assert self.runner is not None
        return self.runner.alg.get_policy()

    def model_meta(self) -> dict[str, Any]:
        return {**self.train_cfg, "num_actions": self.num_actions}

    def training_state(self) -> dict[str, Any]:
        assert self.runner is not None
        return self.runner.training_state()

    def digest_modules(self) -> dict[str, torch.nn.Module]:
        if self.runner is None:
            return {}
        return {"actor": self.runner.alg.get_policy(), "critic": self.runner.alg.critic}

    def train(self, envs: TrainingEnvs) -> str:
        log_dir = str(self.ctx.run.run_dir / "tensorboard") if self.main else None
        runner = self.runner = SkillforgeRunner(envs, copy.deepcopy(self.train_cfg), log_dir, self.device,
                                                self.on_iteration)
        self._time_updates(runner, self.update_threads())
        if self.main:
            (self.ctx.run.run_dir / "model.txt").write_text(runner.construction_log.getvalue())
        if self.init_state is not None:
            attach_anchor(runner.alg, self.init_state, self.config.anchor_weight)
        if self.resumed is not None:
            runner.restore(self.resumed, self.start_iteration)
        elif self.init_state is not None:
            from skillforge.plugins.learners.policies.init import load_init

            load_init(runner.alg.get_policy(), self.init_state, self.config.actor.init_std)
            if self.main:
                print(f"actor from learner.init={self.config.init}, std {self.config.actor.init_std}", file=sys.stderr)
        runner.current_learning_iteration = self.start_iteration
        self.restore_run_state()
        runner.learn(self.config.max_iterations - self.start_iteration)
        return "max_iterations"

    def close_learner(self) -> None:
        if self.runner is not None:
            self.runner.close()

    def _time_updates(self, runner: SkillforgeRunner, threads: int) -> None:
        """Updates run with ``threads`` torch threads, collection with one."""
        update = runner.alg.update

        def update_with_threads() -> dict[str, float]:
            torch.set_num_threads(threads)
            try:
                return update()
            finally:
                torch.set_num_threads(1)

        runner.alg.update = update_with_threads  # type: ignore[method-assign]

    def on_iteration(self, report: IterationReport) -> None:
        self.end_iteration(report.it + 1, report.collect_time, report.learn_time, {
            "phase": "ppo",
            "losses": {k: (v if math.isfinite(v) else None) for k, v in rename_anchor_loss(report.losses).items()},
            "learning_rate": report.learning_rate, "action_std": report.action_std})

