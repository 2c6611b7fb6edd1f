"""One ppo training session: envs, runner, the per-iteration bookkeeping, and a clean end.

Each iteration ends in :meth:`Training.on_iteration` (called from inside rsl-rl's ``learn()``):
metrics row, progress bar, checkpoint and evaluation every ``save_every``, and the budget check.
A budget stop is decided on rank 0 and broadcast, so every rank leaves ``learn()`` after the same
iteration. Only rank 0 writes into the run directory.
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import sys
import time
from typing import Any

import numpy as np
import torch
from skillforge.plugins.learners.ppo import curves
from skillforge.plugins.learners.ppo.checkpoint import read_checkpoint, resolve_checkpoint, write_checkpoint
from skillforge.plugins.learners.ppo.config import Hyperparameters, PPOConfig, as_dict
from skillforge.plugins.learners.ppo.learner import build_train_cfg, process_ranks, resolve_device
from skillforge.plugins.learners.ppo.observations import ObservationLayout, describe_spaces, space_mismatch
from skillforge.plugins.learners.ppo.runner import IterationReport, SkillforgeRunner, all_reduce_sum, broadcast_flag
from skillforge.plugins.learners.ppo.vec_env import TrainingEnvs, summarize
from skillforge.plugins.learners.ppo.workers import make_vector_env
from tqdm import tqdm

import skillforge
from skillforge.errors import CheckpointError, ConfigError
from skillforge.learner import LearnerContext

EVAL_SEED_OFFSET = 10_000  # evaluation episodes use seeds no training env starts from


class _BudgetReached(Exception):
    """Raised from the iteration callback to leave rsl-rl's ``learn()`` after the last iteration."""


class Training:
    def __init__(self, config: PPOConfig, hp: Hyperparameters, ctx: LearnerContext) -> None:
        self.config, self.hp, self.ctx = config, hp, ctx
        self.started = time.monotonic()
        self.rank, self.local_rank, self.world = process_ranks()
        self.main = self.rank == 0
        self.device = resolve_device(config.device, self.local_rank)
        self.layout = ObservationLayout.from_space(ctx.env.observation_space)
        self.spaces = describe_spaces(ctx.env.observation_space, ctx.env.action_space)
        self.num_actions = int(np.prod(ctx.env.action_space.shape))
        self.train_cfg = build_train_cfg(hp, self.layout, config.num_envs, self.num_actions, config.asymmetric_critic,
                                         config.actor_obs)
        self.history = curves.new_history()
        self.start_iteration, self.env_steps = 0, 0
        self.last_row: dict[str, Any] = {}
        self.last_eval: dict[str, float] | None = None
        self.latest_checkpoint: str | None = None
        self.resumed = self._read_resume()
        self.warm_start_left = max(0, config.warm_start_iterations - self.start_iteration)
        if self.warm_start_left and not callable(getattr(ctx.env.unwrapped, "expert_action", None)):
            raise ConfigError(f"learner.warm_start_iterations={config.warm_start_iterations} imitates the task's "
                              f"expert_action(), and task '{ctx.config.selection['task']}' has none; set it to 0")
        if self.resumed is not None and self.warm_start_left and self.start_iteration and self.main:
            # the aggregated demonstrations (uint8 images, hundreds of MB) are not in a checkpoint
            print(f"resuming inside the DAgger warm start at iteration {self.start_iteration}: its aggregated "
                  f"demonstrations are not saved, so iterations {self.start_iteration + 1}-"
                  f"{config.warm_start_iterations} imitate a data set collected from empty; for the same result "
                  "as one uninterrupted run, train it again from the start", file=sys.stderr)

    # ---- setup ----------------------------------------------------------------------------
    def _read_resume(self) -> dict[str, Any] | None:
        if not self.config.resume:
            return None
        path = resolve_checkpoint(self.config.resume)
        payload = read_checkpoint(path, self.device)
        meta = payload["skillforge"]
        mismatch = space_mismatch(meta["spaces"], self.spaces)
        if mismatch:
            raise CheckpointError(f"checkpoint {path} was trained on other spaces ({mismatch}); resume it with "
                                  "the task config it was trained with (config=<run>/config.yaml)")
        if meta["iteration"] >= self.config.max_iterations:
            raise ConfigError(f"checkpoint {path} has done {meta['iteration']} iterations; set "
                              f"learner.max_iterations above {meta['iteration']} to continue it")
        changed = {k: (v, getattr(self.hp, k)) for k, v in meta["hyperparameters"].items()
                   if k in as_dict(self.hp) and as_dict(self.hp)[k] != v}
        if changed and self.main:
            print("resuming with changed hyper-parameters: " + ", ".join(
                f"{k} {old} -> {new}" for k, (old, new) in changed.items()), file=sys.stderr)
        self.start_iteration, self.env_steps = int(meta["iteration"]), int(meta["env_steps"])
        self.history = {k: list(v) for k, v in meta["history"].items()}
        payload["skillforge"]["path"] = str(path)
        return payload

    def _make_envs(self) -> TrainingEnvs:
        n = self.config.num_envs
        indices = [self.rank * n + i for i in range(n)]  # env i of rank r: global index r*n + i
        vector = make_vector_env(self.ctx.env_factory, indices, subprocess=self.config.subprocess_envs,
                                 start_method=self.config.start_method, expert_labels=self.warm_start_left > 0)
        max_steps = int(getattr(self.ctx.config.task, "max_steps", 0) or 0)
        return TrainingEnvs(vector, self.layout, [self.ctx.seed + i for i in indices], max_steps)

    def _update_threads(self) -> int:
        if self.config.torch_threads > 0:
            return self.config.torch_threads
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        return max(1, cores // int(os.getenv("LOCAL_WORLD_SIZE", "1")))

    # ---- the run --------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        previous_threads = torch.get_num_threads()
        torch.manual_seed(self.ctx.seed + self.rank)
        torch.set_num_threads(1)  # while collecting, the cores belong to the env workers (NOTES)
        envs = self._make_envs()
        self.envs = envs
        runner = None
        stop_reason = "interrupted"
        try:
            log_dir = str(self.ctx.run.run_dir / "tensorboard") if self.main else None
            runner = SkillforgeRunner(envs, copy.deepcopy(self.train_cfg), log_dir, self.device, self.on_iteration)
            self.runner = runner
            self._time_updates(runner, self._update_threads())
            if self.main:
                (self.ctx.run.run_dir / "model.txt").write_text(runner.construction_log.getvalue())
            if self.resumed is not None:
                runner.restore(self.resumed, self.start_iteration)
            self.progress = tqdm(total=self.config.max_iterations, initial=self.start_iteration, unit="it",
                                 desc="ppo", file=sys.stderr, dynamic_ncols=True,
                                 disable=not (self.main and self.config.progress))
            try:
                done = self._warm_start(runner, envs)
                if done < self.config.max_iterations:
                    runner.current_learning_iteration = done
                    runner.learn(self.config.max_iterations - done)
                stop_reason = "max_iterations"
            except _BudgetReached:
                stop_reason = "max_wall_time_s"
            return self._summary(stop_reason)
        finally:
            error = sys.exc_info()[0]
            failing = error is not None
            if failing:
                stop_reason = "interrupted" if issubclass(error, KeyboardInterrupt) else "failed"
            if getattr(self, "progress", None) is not None:
                self.progress.close()
            envs.close(terminate=failing)  # after Ctrl-C the workers may be mid-step: do not wait for them
            if self.main and self.history["iteration"]:
                self._draw_curve(stop_reason, quiet=failing)
            if runner is not None:
                self._report_digest(runner)
                runner.close()
            torch.set_num_threads(previous_threads)

    def _draw_curve(self, stop_reason: str, quiet: bool) -> None:
        try:
            curves.write_learning_curve(self.ctx.run.run_dir / "learning_curve.png", self.history,
                                        title=f"{self.ctx.config.selection['task']} · ppo ({stop_reason})")
        except Exception as exc:
            if not quiet:  # a failing run keeps its own error; a finished one reports the curve's
                raise
            print(f"learning curve not written: {exc}", file=sys.stderr)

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

    def _warm_start(self, runner: SkillforgeRunner, envs: TrainingEnvs) -> int:
        """The DAgger iterations before PPO (``imitation.py``); returns the iterations done after them."""
        done = self.start_iteration
        if self.warm_start_left <= 0:
            return done
        from skillforge.plugins.learners.ppo.imitation import DaggerWarmStart

        cfg, actor = self.config, runner.alg.get_policy()
        dagger = DaggerWarmStart(actor, envs, self.layout, iterations=cfg.warm_start_iterations,
                                 steps_per_env=self.train_cfg["num_steps_per_env"], updates=cfg.warm_start_updates,
                                 batch_size=self.hp.minibatch_size, learning_rate=cfg.warm_start_lr,
                                 beta=cfg.warm_start_beta, seed=self.ctx.seed + self.rank, device=self.device,
                                 image_shift=cfg.warm_start_shift, shift_groups=cfg.warm_start_shift_groups,
                                 final_learning_rate=cfg.warm_start_lr_final, last_weight=cfg.warm_start_last_weight,
                                 last_steps=cfg.warm_start_last_steps)
        if runner.is_distributed:  # every rank starts from rank 0's models, and averages its gradients
            runner.alg.broadcast_parameters()
        threads = self._update_threads()
        std = getattr(getattr(actor, "distribution", None), "std_param", None)  # the policy's scalar std
        for index in range(self.start_iteration, cfg.warm_start_iterations):
            started = time.monotonic()
            beta = dagger.collect(index)
            collected = time.monotonic()
            torch.set_num_threads(threads)
            try:
                loss = dagger.fit(index)
            finally:
                torch.set_num_threads(1)
            done = index + 1
            self._end_iteration(done, collected - started, time.monotonic() - collected, {
                "phase": "dagger", "losses": {"imitation": loss if math.isfinite(loss) else None},
                "expert_share": beta, "demonstrations": len(dagger.data), "learning_rate": dagger.learning_rate(index),
                "action_std": float(std.mean().item()) if std is not None else None})
        envs.label_with_expert(False)
        if cfg.warm_start_std is not None:
            if std is None:
                raise ConfigError("learner.warm_start_std needs the actor's scalar std parameter")
            with torch.no_grad():
                std.fill_(cfg.warm_start_std)
        return done

    # ---- each iteration -------------------------------------------------------------------
    def on_iteration(self, report: IterationReport) -> None:
        self._end_iteration(report.it + 1, report.collect_time, report.learn_time, {
            "phase": "ppo", "losses": {k: (v if math.isfinite(v) else None) for k, v in report.losses.items()},
            "learning_rate": report.learning_rate, "action_std": report.action_std})

    def _end_iteration(self, done: int, collect_time: float, learn_time: float, details: dict[str, Any]) -> None:
        """Metrics row, progress, checkpoint every ``save_every`` and the budget check, for either phase."""
        per_iteration = self.hp.rollout_steps * self.world
        self.env_steps += per_iteration
        episodes = summarize(all_reduce_sum(self.envs.stats.drain(), self.runner))
        elapsed = time.monotonic() - self.started
        over_budget = self.config.max_wall_time_s is not None and elapsed >= self.config.max_wall_time_s
        stop = broadcast_flag(over_budget, self.runner)
        last = stop or done == self.config.max_iterations
        row: dict[str, Any] = {
            "iteration": done, "steps": self.env_steps,
            "steps_per_s": per_iteration / max(collect_time + learn_time, 1e-9),
            **episodes, "collect_time_s": collect_time, "learn_time_s": learn_time, **details, "wall_time": elapsed,
        }
        if self.main:
            if done % self.config.save_every == 0 or last:
                self._checkpoint(done, row)
            self.ctx.run.log_metrics(row)
            curves.append(self.history, row)
            self.last_row = row
            self.progress.update(1)
            self.progress.set_postfix_str(_postfix(row, self.config.max_wall_time_s), refresh=False)
        if stop and done != self.config.max_iterations:
            raise _BudgetReached

    def _checkpoint(self, done: int, row: dict[str, Any]) -> None:
        if self.config.eval_episodes > 0:
            self.last_eval = self.evaluate(self.config.eval_episodes)
            row.update({f"eval_{k}": v for k, v in self.last_eval.items()})
        meta = {
            "skillforge_version": skillforge.__version__, "torch_version": torch.__version__,
            "rsl_rl_version": _rsl_rl_version(), "config": self.ctx.config.to_dict(),
            "hyperparameters": as_dict(self.hp), "model": {**self.train_cfg, "num_actions": self.num_actions},
            "spaces": self.spaces, "env_steps": self.env_steps, "world_size": self.world,
            "history": _with_row(self.history, row),
        }
        path = write_checkpoint(self.ctx.run.checkpoint_dir, self.runner.training_state(), done, meta)
        self.latest_checkpoint = str(path)

    def evaluate(self, episodes: int) -> dict[str, float]:
        """Deterministic episodes (the actor's mean) with the traced env 0 on fixed seeds."""
        env, actor = self.ctx.env, self.runner.alg.get_policy()
        successes, returns, lengths = [], [], []
        for k in range(episodes):
            obs, _ = env.reset(seed=self.ctx.seed + EVAL_SEED_OFFSET + k)
            total, steps, done, info = 0.0, 0, False, {}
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
    def _summary(self, stop_reason: str) -> dict[str, Any]:
        row, ev = self.last_row, self.last_eval
        summary: dict[str, Any] = {
            "iterations": row.get("iteration", self.start_iteration), "env_steps": self.env_steps,
            "stop_reason": stop_reason, "resumed_from": (self.resumed or {}).get("skillforge", {}).get("path"),
            "latest_checkpoint": self.latest_checkpoint, "world_size": self.world, "device": self.device,
            "train_success_rate": row.get("success_rate"), "train_mean_reward": row.get("mean_reward"),
            "steps_per_s": row.get("steps_per_s"), "hyperparameters": as_dict(self.hp),
        }
        if ev is not None:  # the run's headline numbers are the final deterministic evaluation's...
            summary.update(episodes=ev["episodes"], success_rate=ev["success_rate"], mean_return=ev["mean_return"],
                           mean_length=ev["mean_length"], headline="evaluation")
        elif row:  # ...or, without one, the last iteration's training episodes
            summary.update(episodes=row["episodes"], success_rate=row["success_rate"], mean_return=row["mean_reward"],
                           mean_length=row["mean_episode_length"], headline="training")
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in summary.items()}

    def _report_digest(self, runner: SkillforgeRunner) -> None:
        """Under torchrun, each rank prints a digest of its parameters: equal digests = ranks in sync."""
        if not runner.is_distributed:
            return
        digest = parameter_digest(runner)
        print(f"[rank {self.rank}/{self.world}] parameter digest {digest}", file=sys.stderr, flush=True)


def parameter_digest(runner: SkillforgeRunner) -> str:
    """sha256 over actor and critic state (parameters and normalizer statistics), in key order."""
    h = hashlib.sha256()
    for name, module in (("actor", runner.alg.get_policy()), ("critic", runner.alg.critic)):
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


def _rsl_rl_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rsl-rl-lib")
    except PackageNotFoundError:
        return "unknown"

