"""One training session of a learner that trains an actor on worker envs: what ppo and dagger share.

A session owns the bookkeeping around the learner's own loop: the envs in worker processes, the
progress bar, a metrics row per iteration, a checkpoint and a traced evaluation every ``save_every``
iterations, the wall-time budget, the summary, the learning curve and a clean end. A learner subclasses
:class:`TrainingSession` and implements ``train`` (its loop, which calls ``end_iteration`` after each
iteration), ``training_state`` and ``restore``, and names its ``actor``.

A budget stop is decided on rank 0 and broadcast, so every rank leaves after the same iteration. Only
rank 0 writes into the run directory.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
import time
from typing import Any, ClassVar

import numpy as np
import torch
from tqdm import tqdm

from skillforge.config import config_differences
from skillforge.env import RobotTaskEnv
from skillforge.errors import CheckpointError, ConfigError, Interrupted
from skillforge.interrupts import StopRequests
from skillforge.learner import LearnerContext
from skillforge.plugins.learners.policies import curves
from skillforge.plugins.learners.policies.checkpoint import read_checkpoint, resolve_checkpoint, write_checkpoint
from skillforge.plugins.learners.policies.config import SessionConfig
from skillforge.plugins.learners.policies.distributed import (
    all_reduce_sum,
    broadcast_flag,
    process_ranks,
    resolve_device,
)
from skillforge.plugins.learners.policies.networks import comparable
from skillforge.plugins.learners.policies.observations import ObservationLayout, describe_spaces, space_mismatch
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs, summarize
from skillforge.plugins.learners.policies.workers import make_vector_env
from skillforge.provenance import provenance
from skillforge.reward import ScoredInBatches

EVAL_SEED_OFFSET = 10_000  # evaluation episodes use seeds no training env starts from


class BudgetReached(Exception):
    """Raised from ``end_iteration`` to leave the learner's loop after the last iteration of the budget."""


class StopRequested(Exception):
    """Raised from ``end_iteration`` to leave the learner's loop after Ctrl-C or SIGTERM, the checkpoint written."""


class TrainingSession:
    """The shared part of one run of an actor-training learner; see the module docstring."""

    learner_name: ClassVar[str] = ""
    expert_labels: ClassVar[bool] = False  # the envs label each observation with the task's expert action

    def __init__(self, config: SessionConfig, ctx: LearnerContext) -> None:
        self.config, self.ctx = config, ctx
        self.started = time.monotonic()
        self.rank, self.local_rank, self.world = process_ranks()
        self.main = self.rank == 0
        self.device = resolve_device(config.device, self.local_rank)
        self.layout = ObservationLayout.from_space(ctx.env.observation_space)
        self.spaces = describe_spaces(ctx.env.observation_space, ctx.env.action_space)
        self.num_actions = int(np.prod(ctx.env.action_space.shape))
        self.history = curves.new_history()
        self.start_iteration, self.env_steps = 0, 0
        self.last_row: dict[str, Any] = {}
        self.last_eval: dict[str, float] | None = None
        self.latest_checkpoint: str | None = None
        self.resumed: dict[str, Any] | None = None
        self.progress: tqdm | None = None
        self.envs: TrainingEnvs | None = None
        self.stops = StopRequests("this iteration")

    # ---- what a learner provides ------------------------------------------------------------
    @property
    def actor(self) -> torch.nn.Module:
        raise NotImplementedError

    def model_meta(self) -> dict[str, Any]:
        """The rsl-rl model config a policy file stores (``policy.build_actor`` reads its ``actor`` part)."""
        raise NotImplementedError

    def train(self, envs: TrainingEnvs) -> str:
        """The learner's loop from ``self.start_iteration``; returns why it stopped (``max_iterations``)."""
        raise NotImplementedError

    def training_state(self) -> dict[str, Any]:
        """The tensors a resume needs, ``actor_state_dict`` among them."""
        raise NotImplementedError

    def digest_modules(self) -> dict[str, torch.nn.Module]:
        """The modules whose parameters must agree across ranks; empty before ``train`` built them."""
        raise NotImplementedError

    def close_learner(self) -> None:
        """Release what ``train`` built (writers, process groups)."""

    # ---- resume -------------------------------------------------------------------------------
    def read_resume(self) -> dict[str, Any] | None:
        """The checkpoint ``learner.resume`` names, checked against this run; sets the counters and history."""
        if not self.config.resume:
            return None
        path = resolve_checkpoint(self.config.resume)
        payload = read_checkpoint(path, self.device, for_training=True)
        meta = payload["skillforge"]
        if meta.get("learner", self.learner_name) != self.learner_name:
            raise CheckpointError(f"checkpoint {path} was written by learner={meta.get('learner')}; resume it with "
                                  f"that learner, or start this one from it (learner.init= where it has one)")
        mismatch = space_mismatch(meta["spaces"], self.spaces)
        if mismatch:
            raise CheckpointError(f"checkpoint {path} was trained on other spaces ({mismatch}); resume it with "
                                  "the task config it was trained with (config=<run>/config.yaml)")
        if meta["iteration"] >= self.config.max_iterations:
            raise ConfigError(f"checkpoint {path} has done {meta['iteration']} iterations; set "
                              f"learner.max_iterations above {meta['iteration']} to continue it")
        saved, wanted = meta.get("model") or {}, self.model_meta()
        changed = [part for part in ("actor", "critic", "obs_groups")
                   if (part in saved or part in wanted) and comparable(saved.get(part)) != comparable(wanted.get(part))]
        if changed:
            raise CheckpointError(f"resume={self.config.resume} was trained with another {' and '.join(changed)} "
                                  "network; resume it with its own config (config=<run>/config.yaml)")
        if self.main:
            differ = config_differences(meta.get("learner_config") or {}, self.ctx.config.to_dict()["learner"])
            if differ:
                print("resuming with changed learner keys: " + ", ".join(
                    f"learner.{key} {old} -> {new}" for key, (old, new) in differ.items()), file=sys.stderr)
        self.start_iteration, self.env_steps = int(meta["iteration"]), int(meta["env_steps"])
        self.history = {k: list(v) for k, v in meta["history"].items()}
        payload["skillforge"]["path"] = str(path)
        self.resumed = payload
        return payload

    # ---- the run --------------------------------------------------------------------------
    def make_envs(self) -> TrainingEnvs:
        n = self.config.num_envs
        indices = [self.rank * n + i for i in range(n)]  # env i of rank r: global index r*n + i
        task = self.ctx.env.unwrapped
        reward = getattr(task, "reward_fn", None)
        batch = reward.batch_scorer(n) if self.config.batch_rewards and isinstance(reward, ScoredInBatches) else None
        vector = make_vector_env(self.ctx.env_factory, indices, subprocess=self.config.subprocess_envs,
                                 start_method=self.config.start_method, expert_labels=self.expert_labels,
                                 learner_scored_reward=batch is not None)
        max_steps = task.max_episode_steps if isinstance(task, RobotTaskEnv) else 0
        return TrainingEnvs(vector, self.layout, [self.ctx.seed + i for i in indices], max_steps, reward_batch=batch,
                            late_rewards=self.config.late_rewards and batch is not None)

    def update_threads(self) -> int:
        if self.config.torch_threads > 0:
            return self.config.torch_threads
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        return max(1, cores // int(os.getenv("LOCAL_WORLD_SIZE", "1")))

    def run(self) -> dict[str, Any]:
        previous_threads = torch.get_num_threads()
        torch.manual_seed(self.ctx.seed + self.rank)
        torch.set_num_threads(1)  # while collecting, the cores belong to the env workers (torch and llvmpipe fight)
        envs = self.envs = self.make_envs()
        stop_reason = "interrupted"
        trained = stopped = False
        try:
            self.progress = tqdm(total=self.config.max_iterations, initial=self.start_iteration, unit="it",
                                 desc=self.learner_name, file=sys.stderr, dynamic_ncols=True,
                                 disable=not (self.main and self.config.progress))
            with self.stops:
                try:
                    stop_reason = self.train(envs)
                except BudgetReached:
                    stop_reason = "max_wall_time_s"
                except StopRequested:
                    stopped = True
            trained = True
            summary = self.summary(stop_reason)
            if stopped:
                raise Interrupted(self._resume_hint(), summary)
            return summary
        finally:
            failing = not trained
            if failing:
                stop_reason = "interrupted" if isinstance(sys.exc_info()[1], KeyboardInterrupt) else "failed"
            if self.progress is not None:
                self.progress.close()
            envs.close(terminate=failing)  # after Ctrl-C the workers may be mid-step: do not wait for them
            if self.main and self.history["iteration"]:
                self._draw_curve(stop_reason, quiet=failing)
            self._report_digest()
            self.close_learner()
            torch.set_num_threads(previous_threads)

    def _draw_curve(self, stop_reason: str, quiet: bool) -> None:
        try:
            curves.write_learning_curve(self.ctx.run.run_dir / "learning_curve.png", self.history,
                                        title=f"{self.ctx.config.selection['task']} · {self.learner_name} ({stop_reason})")
        except Exception as exc:
            if not quiet:  # a failing run keeps its own error; a finished one reports the curve's
                raise
            print(f"learning curve not written: {exc}", file=sys.stderr)

    # ---- each iteration -------------------------------------------------------------------
    def end_iteration(self, done: int, collect_time: float, learn_time: float, details: dict[str, Any]) -> None:
        """Metrics row, progress, checkpoint every ``save_every`` and the budget check, after iteration ``done``."""
        assert self.envs is not None
        per_iteration = self.config.rollout_steps * self.world
        self.env_steps += per_iteration
        episodes = summarize(all_reduce_sum(self.envs.stats.drain(), self.device))
        elapsed = time.monotonic() - self.started
        over_budget = self.config.max_wall_time_s is not None and elapsed >= self.config.max_wall_time_s
        interrupted = broadcast_flag(self.stops.requested is not None, self.device)
        stop = broadcast_flag(over_budget, self.device) or interrupted
        last = stop or done == self.config.max_iterations
        row: dict[str, Any] = {
            "iteration": done, "steps": self.env_steps,
            "steps_per_s": per_iteration / max(collect_time + learn_time, 1e-9),
            **episodes, "collect_time_s": collect_time, "learn_time_s": learn_time, **details, "wall_time": elapsed,
        }
        if self.main:
            if done % self.config.save_every == 0 or last:
                self._checkpoint(done, row, evaluate=not interrupted)
            self.ctx.run.log_metrics(row)
            curves.append(self.history, row)
            self.last_row = row
            if self.progress is not None:
                self.progress.update(1)
                self.progress.set_postfix_str(_postfix(row, self.config.max_wall_time_s), refresh=False)
        if interrupted and done != self.config.max_iterations:  # a stop asked during the last one: it is done
            raise StopRequested
        if stop and done != self.config.max_iterations:
            raise BudgetReached

    def _resume_hint(self) -> str:
        run_dir = self.ctx.run.run_dir
        done = self.last_row.get("iteration", self.start_iteration)
        if self.latest_checkpoint is None:
            return f"stopped before the first iteration ended; nothing to resume in {run_dir}"
        return (f"stopped after iteration {done} of {self.config.max_iterations}, checkpoint {self.latest_checkpoint}; "
                f"continue with: skillforge run config={run_dir}/config.yaml resume={run_dir}")

    def _checkpoint(self, done: int, row: dict[str, Any], evaluate: bool = True) -> None:
        if evaluate and self.config.eval_episodes > 0:
            self.last_eval = self.evaluate(self.config.eval_episodes)
            row.update({f"eval_{k}": v for k, v in self.last_eval.items()})
        meta = {
            "learner": self.learner_name, "config": self.ctx.config.to_dict(),
            "learner_config": self.ctx.config.to_dict()["learner"], "model": self.model_meta(),
            "spaces": self.spaces, "view": self.view(), "env_steps": self.env_steps, "world_size": self.world,
            "history": _with_row(self.history, row), "provenance": provenance(),
        }
        assert self.envs is not None
        state = {**self.training_state(), "run_state": {"envs": self.envs.state(), "torch_rng": torch.get_rng_state()}}
        try:
            path = write_checkpoint(self.ctx.run.checkpoint_dir, state, done, meta)
        except OSError as exc:  # disk full, a quota, a directory gone: stop cleanly, keep what was written
            kept = f"the last one written is kept: {self.latest_checkpoint}" if self.latest_checkpoint else \
                "none was written before"
            raise CheckpointError(f"could not write the checkpoint of iteration {done} to "
                                  f"{self.ctx.run.checkpoint_dir}: {exc.strerror or exc}; {kept}") from exc
        self.latest_checkpoint = str(path)

    def restore_run_state(self) -> None:
        """On a resume, right before the learner's loop: the envs and torch's RNG as the checkpoint left them, so
        that the resumed run goes on exactly as the interrupted one would have (a checkpoint without them, from
        before they were saved, resumes with fresh episodes)."""
        saved = (self.resumed or {}).get("run_state")
        if saved is None or self.envs is None:
            return
        self.envs.restore(saved["envs"])
        torch.set_rng_state(saved["torch_rng"])

    def view(self) -> dict[str, Any] | None:
        """What the task says shapes its images (``ImageView``), kept in the file for the policy's users."""
        from skillforge.capabilities import ImageView

        task = self.ctx.env.unwrapped
        return task.view_config() if isinstance(task, ImageView) else None

    def evaluate(self, episodes: int) -> dict[str, float]:
        """Deterministic episodes (the actor's mean) with the traced env 0 on fixed seeds, marked as evaluations:
        the task's training aids (a context pool, starts along the way) do not apply to them."""
        env, actor = self.ctx.env, self.actor
        successes, returns, lengths = [], [], []
        for k in range(episodes):
            obs, _ = env.reset(seed=self.ctx.seed + EVAL_SEED_OFFSET + k, options={"evaluation": True})
            total, steps, done, info, terminated = 0.0, 0, False, {}, False
            while not done:
                batch = self.layout.to_tensordict({key: np.asarray(v)[None] for key, v in obs.items()}, self.device)
                with torch.inference_mode():
                    action = actor(batch)[0].to("cpu", torch.float32).numpy()
                obs, reward, terminated, truncated, info = env.step(action.reshape(env.action_space.shape))
                total, steps, done = total + float(reward), steps + 1, terminated or truncated
            successes.append(bool(info.get("success", terminated)))
            returns.append(total)
            lengths.append(steps)
        return {"success_rate": float(np.mean(successes)), "mean_return": float(np.mean(returns)),
                "mean_length": float(np.mean(lengths)), "episodes": episodes}

    # ---- the end --------------------------------------------------------------------------
    def summary(self, stop_reason: str) -> dict[str, Any]:
        row, ev = self.last_row, self.last_eval
        summary: dict[str, Any] = {
            "iterations": row.get("iteration", self.start_iteration), "env_steps": self.env_steps,
            "stop_reason": stop_reason, "resumed_from": (self.resumed or {}).get("skillforge", {}).get("path"),
            "latest_checkpoint": self.latest_checkpoint, "world_size": self.world, "device": self.device,
            "train_success_rate": row.get("success_rate"), "train_mean_reward": row.get("mean_reward"),
            "steps_per_s": row.get("steps_per_s"),
        }
        if ev is not None:  # the run's headline numbers are the final deterministic evaluation's...
            summary.update(episodes=ev["episodes"], success_rate=ev["success_rate"], mean_return=ev["mean_return"],
                           mean_length=ev["mean_length"], headline="evaluation")
        elif row:  # ...or, without one, the last iteration's training episodes
            summary.update(episodes=row["episodes"], success_rate=row["success_rate"], mean_return=row["mean_reward"],
                           mean_length=row["mean_episode_length"], headline="training")
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in summary.items()}

    def _report_digest(self) -> None:
        """Under torchrun, each rank prints a digest of its parameters: equal digests = ranks in sync."""
        modules = self.digest_modules()
        if self.world <= 1 or not modules:
            return
        digest = parameter_digest(modules)
        print(f"[rank {self.rank}/{self.world}] parameter digest {digest}", file=sys.stderr, flush=True)


def parameter_digest(modules: dict[str, torch.nn.Module]) -> str:
    """sha256 over the modules' state (parameters and normalizer statistics), in key order."""
    h = hashlib.sha256()
    for name, module in modules.items():
        for key, tensor in module.state_dict().items():
            h.update(f"{name}.{key}".encode())
            h.update(tensor.detach().to("cpu").contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


def _with_row(history: dict[str, list], row: dict[str, Any]) -> dict[str, list]:
    """The history including ``row`` (the checkpoint is written before the row is appended)."""
    merged = {k: list(v) for k, v in history.items()}
    curves.append(merged, row)
    return merged


def _postfix(row: dict[str, Any], wall_budget_s: float | None = None) -> str:
    """Speed and success; with a wall-time budget also the time left, since the bar's ETA counts iterations."""
    success = row.get("success_rate")
    text = f"{row['steps_per_s']:.0f} steps/s"
    if success is not None and not (isinstance(success, float) and math.isnan(success)):
        text += f", success {success:.2f}"
    if "eval_success_rate" in row:
        text += f", eval {row['eval_success_rate']:.2f}"
    if wall_budget_s is not None:
        left = max(0, int(wall_budget_s - row["wall_time"]))
        text += f", budget left {left // 3600}:{left // 60 % 60:02d}:{left % 60:02d}"
    return text
