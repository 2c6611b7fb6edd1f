"""One dagger training session: the aggregated-data imitation loop inside the shared session."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import torch

from skillforge.capabilities import ExpertTask
from skillforge.errors import CheckpointError, ConfigError
from skillforge.learner import LearnerContext
from skillforge.plugins.learners.dagger.config import DaggerConfig
from skillforge.plugins.learners.dagger.imitation import Dagger
from skillforge.plugins.learners.policies.distributed import broadcast_module, start_process_group
from skillforge.plugins.learners.policies.networks import actor_model
from skillforge.plugins.learners.policies.policy import build_actor
from skillforge.plugins.learners.policies.session import TrainingSession
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs

DATA_FILE = "demonstrations.npz"  # the aggregated data set of the latest checkpoint, beside it


class DaggerTraining(TrainingSession):
    learner_name = "dagger"
    expert_labels = True  # the workers label every observation with the task's expert action

    def __init__(self, config: DaggerConfig, ctx: LearnerContext) -> None:
        super().__init__(config, ctx)
        self.config: DaggerConfig = config
        if not isinstance(ctx.env.unwrapped, ExpertTask):
            raise ConfigError(f"learner=dagger imitates the task's expert, and task '{ctx.config.selection['task']}' "
                              "has none (skillforge.capabilities.ExpertTask); choose another learner=")
        self.model = actor_model(config.actor, self.layout, self.num_actions)
        self._actor: torch.nn.Module | None = None
        self.dagger: Dagger | None = None
        self.owns_process_group = False
        self.init_state = None
        if self.read_resume() is None and config.init:
            from skillforge.plugins.learners.policies.init import read_init

            self.init_state = read_init(config, self.layout, self.num_actions, "DAgger")

    @property
    def actor(self) -> torch.nn.Module:
        assert self._actor is not None
        return self._actor

    def model_meta(self) -> dict[str, Any]:
        return self.model

    def training_state(self) -> dict[str, Any]:
        assert self.dagger is not None
        return {"actor_state_dict": self.actor.state_dict(), "optimizer_state_dict": self.dagger.optimizer.state_dict(),
                "dagger_state": self.dagger.state()}

    def _checkpoint(self, done: int, row: dict[str, Any], evaluate: bool = True) -> None:
        """The aggregated demonstrations beside the checkpoint (``checkpoints/demonstrations.npz``, the latest
        only, written first): with them a resume goes on exactly as the uninterrupted run would."""
        assert self.dagger is not None
        if self.config.save_data:
            directory = self.ctx.run.checkpoint_dir
            directory.mkdir(parents=True, exist_ok=True)
            try:
                self.dagger.data.save(directory / DATA_FILE, done)
            except OSError as exc:
                raise CheckpointError(f"could not write DAgger's demonstrations of iteration {done} to {directory}: "
                                      f"{exc.strerror or exc}; the last checkpoint written is kept: "
                                      f"{self.latest_checkpoint}") from exc
        super()._checkpoint(done, row, evaluate)

    def _restore_dagger(self, dagger: Dagger) -> None:
        """On a resume: the data set, the sampling RNG and the envs as the checkpoint left them, when the
        checkpoint's demonstrations are beside it; otherwise say what the run goes on without."""
        assert self.resumed is not None
        path = Path(self.resumed["skillforge"]["path"]).parent / DATA_FILE
        state = self.resumed.get("dagger_state")
        if state is not None and self.world == 1 and dagger.data.load(path, self.start_iteration):
            dagger.restore(state)
            self.restore_run_state()
            return
        if self.main:
            print(f"resuming DAgger at iteration {self.start_iteration} without its aggregated demonstrations ({path} "
                  f"is missing, of another iteration{', or the run has several processes' if self.world > 1 else ''}"
                  f"), so iterations {self.start_iteration + 1}-{self.config.max_iterations} imitate a data set "
                  "collected from empty; for the same result as one uninterrupted run, resume from the latest "
                  "checkpoint or train it again", file=sys.stderr)

    def digest_modules(self) -> dict[str, torch.nn.Module]:
        return {} if self._actor is None else {"actor": self._actor}

    def train(self, envs: TrainingEnvs) -> str:
        cfg = self.config
        self.owns_process_group = start_process_group(self.device)
        actor = self._actor = build_actor(self.model, self.layout, self.device)
        dagger = self.dagger = Dagger(
            actor, envs, self.layout, iterations=cfg.max_iterations, steps_per_env=cfg.rollout_steps // cfg.num_envs,
            updates=cfg.updates, batch_size=cfg.batch_size, learning_rate=cfg.learning_rate, beta=cfg.beta,
            seed=self.ctx.seed + self.rank, device=self.device, image_shift=cfg.shift, shift_groups=cfg.shift_groups,
            final_learning_rate=cfg.learning_rate_final, last_weight=cfg.last_weight, last_steps=cfg.last_steps)
        if self.resumed is not None:
            actor.load_state_dict(self.resumed["actor_state_dict"], strict=True)
            dagger.optimizer.load_state_dict(self.resumed["optimizer_state_dict"])
            self._restore_dagger(dagger)
        elif self.init_state is not None:
            from skillforge.plugins.learners.policies.init import load_init

            load_init(actor, self.init_state, cfg.actor.init_std)
            if self.main:
                print(f"actor from learner.init={cfg.init}", file=sys.stderr)
        broadcast_module(actor)  # every rank starts from rank 0's actor, and averages its gradients
        threads = self.update_threads()
        for index in range(self.start_iteration, cfg.max_iterations):
            started = time.monotonic()
            beta = dagger.collect(index)
            collected = time.monotonic()
            torch.set_num_threads(threads)
            try:
                loss = dagger.fit(index)
            finally:
                torch.set_num_threads(1)
            self.end_iteration(index + 1, collected - started, time.monotonic() - collected, {
                "phase": "dagger", "losses": {"imitation": loss if math.isfinite(loss) else None},
                "expert_share": beta, "demonstrations": len(dagger.data), "learning_rate": dagger.learning_rate(index),
                "action_std": float(actor.distribution.std_param.mean().item())})
        return "max_iterations"

    def close_learner(self) -> None:
        if self.owns_process_group and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()
