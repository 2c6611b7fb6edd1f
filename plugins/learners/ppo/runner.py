"""rsl-rl's ``OnPolicyRunner`` with what skillforge needs changed, and nothing else.

- Multi-process training on CPU: rsl-rl's ``_configure_multi_gpu`` hard-codes NCCL and
  ``cuda:LOCAL_RANK`` (rsl-rl 5.5's ``_configure_multi_gpu``); on CPU we start the same data-parallel path with ``gloo``.
- Checkpoints are ours (atomic, with metadata, loaded with ``weights_only=True``): the runner's
  own ``save`` calls inside ``learn()`` are turned off.
- Each iteration ends in a callback (metrics, progress, checkpoints, budget); rsl-rl's console
  report is silenced, its TensorBoard writer kept.
- A shared CNN appears in both actor and critic parameter lists, so rsl-rl's optimizer would hold it
  twice (torch warns, and Adam steps it twice an update): the optimizer is rebuilt over unique ones.
- Envs that pay each step's rewards a step late (``TrainingEnvs.late_rewards``): the rewards are added to the
  storage's step they belong to, the logger sees each step once its rewards are in, and the returns are computed
  only after the rollout's last step is paid.
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch.distributed as dist
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils.logger import Logger


@dataclass(frozen=True)
class IterationReport:
    """What rsl-rl knows at the end of an iteration (``it`` counts from 0)."""

    it: int
    collect_time: float
    learn_time: float
    losses: dict[str, float]
    learning_rate: float
    action_std: float


class _CallbackLogger(Logger):
    """rsl-rl's logger writing TensorBoard as before, without its console report, then calling back."""

    on_iteration: Callable[[IterationReport], None] = staticmethod(lambda report: None)

    def log(self, **kwargs: Any) -> None:  # type: ignore[override]
        with contextlib.redirect_stdout(io.StringIO()):
            super().log(**kwargs)
        self.on_iteration(IterationReport(
            it=kwargs["it"], collect_time=kwargs["collect_time"], learn_time=kwargs["learn_time"],
            losses=dict(kwargs["loss_dict"]), learning_rate=float(kwargs["learning_rate"]),
            action_std=float(kwargs["action_std"].mean().item())))


class SkillforgeRunner(OnPolicyRunner):
    """An ``OnPolicyRunner`` that trains on CPU under torchrun (gloo) and reports each iteration."""

    def __init__(self, env: Any, train_cfg: dict, log_dir: str | None, device: str,
                 on_iteration: Callable[[IterationReport], None]) -> None:
        self.owns_process_group = False
        self.construction_log = io.StringIO()  # rsl-rl prints the models and observation sets
        with contextlib.redirect_stdout(self.construction_log):
            super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.logger = _CallbackLogger(log_dir=log_dir, cfg=self.cfg, env_cfg=env.cfg, num_envs=env.num_envs,
                                      is_distributed=self.is_distributed, gpu_world_size=self.gpu_world_size,
                                      gpu_global_rank=self.gpu_global_rank, device=self.device)
        self.logger.git_status_repos = []  # rsl-rl would diff the enclosing git repository into every run
        self.logger.on_iteration = on_iteration
        self._deduplicate_optimizer()
        if getattr(env, "late_rewards", False):
            self._take_late_rewards(env)

    def _take_late_rewards(self, env: Any) -> None:
        """``env.step`` returns step t's rewards without the learned reward, which arrives during step t + 1
        (or from ``env.settle()``): it goes into the storage's step t, where PPO's time-out bootstrap already is
        (both add), and step t reaches the logger with it. ``compute_returns`` settles the rollout's last step."""
        alg, log_step = self.alg, self.logger.process_env_step
        held: list[tuple] = []

        def hold(rewards, dones, extras, intrinsic_rewards=None) -> None:
            held.append((rewards.clone(), dones, extras, intrinsic_rewards))

        def add(late) -> None:
            storage = alg.storage
            assert storage.step > 0 and len(held) == 1, "a late reward without its step"
            storage.rewards[storage.step - 1] += late.view(-1, 1).to(storage.rewards.device)
            rewards, dones, extras, intrinsic_rewards = held.pop()
            log_step(rewards + late.to(rewards.device), dones, extras, intrinsic_rewards)

        compute_returns = alg.compute_returns

        def settled_returns(obs) -> None:
            env.settle()
            compute_returns(obs)

        self.logger.process_env_step = hold
        env.on_late_rewards = add
        alg.compute_returns = settled_returns

    def _configure_multi_gpu(self) -> None:
        if int(os.getenv("WORLD_SIZE", "1")) <= 1 or str(self.device).startswith("cuda"):
            super()._configure_multi_gpu()  # single process, or rsl-rl's own NCCL path on GPUs
            self.owns_process_group = self.is_distributed
            return
        self.gpu_world_size = int(os.environ["WORLD_SIZE"])
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        self.is_distributed = True
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": self.gpu_world_size}
        if not dist.is_initialized():
            dist.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=self.gpu_world_size)
            self.owns_process_group = True

    def _deduplicate_optimizer(self) -> None:
        alg = self.alg
        params = list(dict.fromkeys(p for group in alg.optimizer.param_groups for p in group["params"]))
        if len(params) < sum(len(group["params"]) for group in alg.optimizer.param_groups):
            alg.optimizer = type(alg.optimizer)(params, lr=alg.learning_rate)

    def save(self, path: str, infos: dict | None = None) -> None:
        """Off: ``learn()`` calls this with rsl-rl's file names; our checkpoints come from the learner."""

    def training_state(self) -> dict[str, Any]:
        """rsl-rl's saved state (models and optimizer) in its own key names."""
        return self.alg.save()

    def restore(self, state: dict[str, Any], iteration: int) -> None:
        """Load models and optimizer; the next iteration is ``iteration`` (iterations done so far)."""
        self.alg.load(state, None, strict=True)
        self.current_learning_iteration = iteration

    def close(self) -> None:
        if self.logger.writer is not None:
            self.logger.writer.close()
        if self.owns_process_group and dist.is_initialized():
            dist.destroy_process_group()
