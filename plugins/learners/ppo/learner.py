"""The ``ppo`` learner: rsl-rl's PPO with a CNN actor and critic, configured from a ``PPOConfig``.

Tracing: the training envs run in worker processes and are not traced; env 0 of the run (``ctx.env``,
in this process) plays ``eval_episodes`` deterministic episodes at every checkpoint, and those are
the run's trace: the policy as it was at each checkpoint, on the same fixed set of seeds.
"""

from __future__ import annotations

import copy
from typing import Any

from skillforge.learner import LearnerContext
from skillforge.plugins.learners.policies.networks import model_cfg
from skillforge.plugins.learners.policies.observations import ObservationLayout
from skillforge.plugins.learners.ppo.config import PPOConfig, check_config, num_mini_batches


class PPOLearner:
    """Trains with rsl-rl's ``OnPolicyRunner``; the config is checked when built, before a run directory exists."""

    def __init__(self, config: PPOConfig) -> None:
        check_config(config)
        self.config = config

    def prepare(self, plugins, env) -> None:
        """A ``learner.init`` policy must load and fit this actor before the run directory exists."""
        if self.config.init:
            from skillforge.plugins.learners.policies.init import read_init

            layout = ObservationLayout.from_space(env.observation_space)
            read_init(self.config, layout, int(env.action_space.shape[0]), "PPO")

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        from skillforge.plugins.learners.ppo.training import PPOTraining

        return PPOTraining(self.config, ctx).run()


def build_train_cfg(config: PPOConfig, layout: ObservationLayout, num_actions: int) -> dict[str, Any]:
    """rsl-rl 5.5's runner config: algorithm, actor and critic (CNN models when they see an image)."""
    actor, critic, alg = config.actor, config.critic, config.algorithm
    groups = layout.model_groups(critic.privileged, actor.observations)
    share = critic.share_cnn and layout.has_images(groups["actor"]) and layout.has_images(groups["critic"])
    return {
        "num_steps_per_env": config.rollout_steps // config.num_envs,
        "save_interval": 10**9,  # rsl-rl's own saves are off (SkillforgeRunner.save); ours follow save_every
        "check_for_nan": True,
        "logger": "tensorboard",
        "obs_groups": copy.deepcopy(groups),
        "algorithm": {
            "class_name": "rsl_rl.algorithms:PPO", "num_learning_epochs": alg.num_epochs,
            "num_mini_batches": num_mini_batches(config), "clip_param": alg.clip_param, "gamma": alg.gamma,
            "lam": alg.lam, "value_loss_coef": alg.value_loss_coef, "entropy_coef": alg.entropy_coef,
            "learning_rate": alg.learning_rate, "max_grad_norm": alg.max_grad_norm, "use_clipped_value_loss": True,
            "schedule": alg.schedule, "desired_kl": alg.desired_kl, "optimizer": "adam", "share_cnn_encoders": share,
        },
        "actor": model_cfg(actor, layout, groups["actor"], actor.hidden_dims, distribution=True),
        "critic": model_cfg(actor, layout, groups["critic"], critic.hidden_dims, distribution=False),
    }
