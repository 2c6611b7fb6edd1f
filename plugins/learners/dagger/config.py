"""The dagger learner's config: the shared run keys, the imitation's own, and the actor (``learner.actor.*``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from skillforge.errors import ConfigError
from skillforge.fields import setting
from skillforge.plugins.learners.policies.config import ActorConfig, SessionConfig, check_actor, check_session


@dataclass(kw_only=True)
class DaggerConfig(SessionConfig):
    max_iterations: int = setting(40, "DAgger iterations: each collects rollout_steps env steps, then fits the actor")
    save_every: int = setting(20, "write checkpoints/model_<iter>.pt every N iterations (and at the end)")
    save_data: bool = setting(True, "keep the aggregated demonstrations of the latest checkpoint beside it "
                                    "(checkpoints/demonstrations.npz, about 7 kB a 48 px sample), so that resume= "
                                    "goes on exactly as the uninterrupted run")
    beta: float = setting(0.5, "share of the expert's own actions executed in the first iteration (falls linearly "
                               "to 0 at the last)")
    updates: int = setting(100, "minibatches of imitation per iteration, drawn from all data so far")
    batch_size: int = setting(256, "samples per imitation minibatch")
    learning_rate: float = setting(1e-3, "Adam learning rate of the imitation")
    learning_rate_final: float | None = setting(None, "the learning rate at the last iteration, reached by a cosine "
                                                      "from learning_rate (null: fixed)")
    shift: int = setting(0, "pixels each minibatch's images are shifted by at random (edge-padded; against "
                            "memorizing objects, docs/lab/dagger-runs.md)")
    shift_groups: list[str] | None = setting(None, "the image groups shift moves (null: every one), e.g. [image] "
                                                   "to keep a wrist view unshifted")
    last_weight: float = setting(1.0, "weight in the imitation loss of each episode's last action (the one that "
                                      "commits, e.g. where the grasp closes) against 1 for the others")
    last_steps: int = setting(1, "how many of each episode's last actions get last_weight (2: also the move "
                                 "before it)")
    init: str | None = setting(None, "start the actor from a trained policy instead of at random: a run directory, a "
                                  "policy file or pretrained:NAME (its network must match learner.actor); the "
                                  "aggregated data set starts empty, so this goes on imitating on this run's objects")
    init_member: int | None = setting(None, "with learner.init an ensemble: which member's actor to start from")
    actor: ActorConfig = field(default_factory=ActorConfig)


def check_config(config: DaggerConfig) -> None:
    """One-line errors before anything is built."""
    check_session(config)
    check_actor(config.actor)
    if config.late_rewards:
        raise ConfigError("learner.late_rewards hands rewards to PPO a step late; dagger learns from the expert's "
                          "actions, not rewards: drop it (or use learner=ppo)")
    if not 0.0 <= config.beta <= 1.0:
        raise ConfigError(f"learner.beta={config.beta} must be in [0, 1]")
    if config.updates < 1 or config.batch_size < 1:
        raise ConfigError("learner.updates and learner.batch_size must be at least 1")
    for key in ("learning_rate", "learning_rate_final"):
        rate = getattr(config, key)
        if rate is not None and not (math.isfinite(rate) and rate > 0):
            raise ConfigError(f"learner.{key}={rate} must be a learning rate > 0")


LEGACY = {"warm_start_iterations": "max_iterations", "warm_start_beta": "beta", "warm_start_updates": "updates",
          "warm_start_shift": "shift", "warm_start_shift_groups": "shift_groups", "warm_start_lr": "learning_rate",
          "warm_start_lr_final": "learning_rate_final", "warm_start_last_weight": "last_weight",
          "warm_start_last_steps": "last_steps"}
LEGACY_SESSION = ("max_wall_time_s", "rollout_steps", "num_envs", "subprocess_envs", "start_method", "save_every",
                  "eval_episodes", "torch_threads", "device", "progress")
LEGACY_ACTOR = {"image_encoder": "image_encoder", "cnn_channels": "cnn_channels", "cnn_kernels": "cnn_kernels",
                "cnn_strides": "cnn_strides", "hidden_dims": "hidden_dims", "obs_normalization": "obs_normalization",
                "actor_obs": "observations"}


def from_warm_start(old: dict[str, Any]) -> dict[str, Any]:
    """The dagger section equivalent to a learner=ppo section of a run that was DAgger only (its warm start as long
    as the run): what the shipped members were trained with, in today's keys. PPO's own keys (its learning rate,
    clip, std after the warm start...) did nothing in such a run and are dropped; the imitation's batch was PPO's
    ``minibatch_size``."""
    new: dict[str, Any] = {LEGACY[k]: v for k, v in old.items() if k in LEGACY and v is not None}
    new.update({k: old[k] for k in LEGACY_SESSION if old.get(k) is not None})
    if old.get("minibatch_size") is not None:
        new["batch_size"] = old["minibatch_size"]
    new["actor"] = {LEGACY_ACTOR[k]: old[k] for k in LEGACY_ACTOR if old.get(k) is not None}
    return new
