"""The ppo learner's config, in rsl-rl's own sections: ``algorithm``, ``actor``, ``critic``, plus the run keys.

The defaults were chosen for 48x48 images, sparse reward and episodes of <= 20 steps on a 2-core CPU: a
half-width Nature CNN (136 µs a sample for forward+backward of actor and critic), short rollouts so an
iteration takes seconds, exploration from a wide initial std, and a fixed learning rate: with sparse
reward, rsl-rl's KL-adaptive schedule sat at its 1e-5 floor between successes and needed ~2.5x the env
steps (reach, 6 cm, 20 steps: 90% success after ~15k steps fixed, ~37k adaptive). A paper's numbers
belong to the task they were tuned for: ``preset=paper`` with ``task=grasp`` is the grasping paper's
Table 2 (tasks/grasp/presets/paper.yaml).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from skillforge.errors import ConfigError
from skillforge.fields import setting
from skillforge.plugins.learners.policies.config import (
    ActorConfig,
    SessionConfig,
    check_actor,
    check_session,
)

SCHEDULES = ("fixed", "adaptive")


@dataclass(kw_only=True)
class AlgorithmConfig:
    """rsl-rl's ``algorithm`` section (PPO)."""

    gamma: float = setting(0.99, "discount factor γ", above=0, at_most=1)
    lam: float = setting(0.95, "GAE λ", at_least=0, at_most=1)
    learning_rate: float = setting(3e-4, "Adam learning rate", above=0)
    schedule: str = setting("fixed", "learning-rate schedule: fixed | adaptive (KL-driven)", choices=SCHEDULES)
    desired_kl: float = setting(0.01, "KL target of the adaptive schedule", above=0)
    clip_param: float = setting(0.2, "PPO clip ε", above=0)
    num_epochs: int = setting(5, "passes over each rollout (rsl-rl's num_learning_epochs)", at_least=1)
    minibatch_size: int = setting(256, "samples per gradient step, rounded so the rollout splits evenly "
                                    "(rsl-rl's num_mini_batches = rollout_steps / minibatch_size)", at_least=1)
    entropy_coef: float = setting(0.005, "entropy bonus weight", at_least=0)
    value_loss_coef: float = setting(1.0, "value loss weight", at_least=0)
    max_grad_norm: float = setting(1.0, "gradient norm clip", above=0)


@dataclass(kw_only=True)
class CriticConfig:
    """rsl-rl's ``critic`` section; its image encoder is laid out as the actor's (``learner.actor.cnn_*``)."""

    hidden_dims: list[int] = setting([256, 128], "MLP layers after the encoder", at_least=1)
    share_cnn: bool = setting(False, "actor and critic share one CNN encoder (the grasping paper's Fig. 2)")
    privileged: bool = setting(True, "the critic also sees the 'privileged' observation group when there is one "
                                  "(an asymmetric critic)")


@dataclass(kw_only=True)
class PPOConfig(SessionConfig):
    init: str | None = setting(None, "start the actor from a trained policy: a run directory, a policy file or "
                                  "pretrained:NAME (its network must match learner.actor; its std is set to "
                                  "learner.actor.init_std); the critic starts fresh")
    init_member: int | None = setting(None, "with learner.init an ensemble: which member's actor to start from")
    anchor_weight: float = setting(0.0, "with learner.init: weight of the mean squared distance between the actor's "
                                        "mean action and the initial actor's, added to PPO's loss (0: off)",
                                   at_least=0)
    algorithm: AlgorithmConfig = field(default_factory=AlgorithmConfig)
    actor: ActorConfig = field(default_factory=ActorConfig)
    critic: CriticConfig = field(default_factory=CriticConfig)


def check_config(config: PPOConfig) -> None:
    """One-line errors before anything is built."""
    check_session(config)
    check_actor(config.actor)
    if config.anchor_weight > 0 and not config.init:
        raise ConfigError(f"learner.anchor_weight={config.anchor_weight} holds the actor near the one it starts from, "
                          "and there is none: set learner.init=RUN|FILE|pretrained:NAME or drop learner.anchor_weight")


def num_mini_batches(config: PPOConfig) -> int:
    """rsl-rl splits a rollout into equal parts: the count closest to ``minibatch_size`` samples each."""
    return max(1, round(config.rollout_steps / config.algorithm.minibatch_size))


LEGACY_ALGORITHM = ("gamma", "lam", "learning_rate", "schedule", "desired_kl", "clip_param", "num_epochs",
                    "minibatch_size", "entropy_coef", "value_loss_coef", "max_grad_norm")
LEGACY_ACTOR = {"image_encoder": "image_encoder", "cnn_channels": "cnn_channels", "cnn_kernels": "cnn_kernels",
                "cnn_strides": "cnn_strides", "hidden_dims": "hidden_dims", "obs_normalization": "obs_normalization",
                "init_std": "init_std", "actor_obs": "observations"}
LEGACY_PAPER = {"gamma": 0.993, "learning_rate": 4e-4, "clip_param": 0.07, "lam": 0.95, "rollout_steps": 2800,
                "num_epochs": 10, "minibatch_size": 128, "schedule": "fixed", "share_cnn": True}
LEGACY_DROPPED = ("preset",)


def upgrade(section: dict[str, Any]) -> dict[str, Any]:
    """A ``learner`` section written before the sections (flat keys, ``preset``, ``warm_start_*``) in today's terms.

    A config whose DAgger warm start was the whole run is learner=dagger's now, and one that went on with PPO is
    two runs; both are refused here with what to run instead.
    """
    legacy = (*LEGACY_ALGORITHM, *LEGACY_ACTOR, "asymmetric_critic", "share_cnn", "preset")
    if not any(k in legacy or k.startswith("warm_start_") for k in section):
        return section
    warm = int(section.get("warm_start_iterations") or 0)
    if warm:
        raise ConfigError(f"this config is from before learner=dagger: its first {warm} iterations imitate the expert "
                          "(learner.warm_start_*); run learner=dagger for them (its keys drop the warm_start_ prefix), "
                          "then learner=ppo learner.init=<that run> for the rest (plugins/learners/dagger/README.md)")
    old = dict(section)
    if old.get("preset") == "paper":  # a null key meant the preset's value
        old = {**{k: v for k, v in LEGACY_PAPER.items()}, **{k: v for k, v in old.items() if v is not None}}
    new: dict[str, Any] = {k: v for k, v in old.items() if k not in (*LEGACY_ALGORITHM, *LEGACY_ACTOR, "share_cnn",
                                                                       "asymmetric_critic", *LEGACY_DROPPED)
                           and not k.startswith("warm_start_") and v is not None}
    new["algorithm"] = {k: old[k] for k in LEGACY_ALGORITHM if old.get(k) is not None}
    new["actor"] = {LEGACY_ACTOR[k]: old[k] for k in LEGACY_ACTOR if old.get(k) is not None}
    new["critic"] = {k: v for k, v in (("share_cnn", old.get("share_cnn")), ("privileged", old.get("asymmetric_critic")),
                                       ("hidden_dims", old.get("hidden_dims"))) if v is not None}
    if old.get("rollout_steps") is not None:
        new["rollout_steps"] = old["rollout_steps"]
    return new
