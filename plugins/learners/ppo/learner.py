"""The ``ppo`` learner: rsl-rl's PPO with a CNN actor and critic, configured from a ``PPOConfig``.

Tracing: the training envs run in worker processes and are not traced; env 0 of the run (``ctx.env``,
in this process) plays ``eval_episodes`` deterministic episodes at every checkpoint, and those are
the run's trace: the policy as it was at each checkpoint, on the same fixed set of seeds.
"""

from __future__ import annotations

import copy
import os
from typing import Any

from skillforge.plugins.learners.ppo.config import Hyperparameters, PPOConfig, num_mini_batches, resolve_hyperparameters
from skillforge.plugins.learners.ppo.observations import ObservationLayout

from skillforge.learner import LearnerContext


class PPOLearner:
    """Trains with rsl-rl's ``OnPolicyRunner``; the config is checked when built, before a run directory exists."""

    def __init__(self, config: PPOConfig) -> None:
        self.config = config
        self.hyperparameters = resolve_hyperparameters(config)

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        from skillforge.plugins.learners.ppo.training import Training

        return Training(self.config, self.hyperparameters, ctx).run()


def build_train_cfg(hp: Hyperparameters, layout: ObservationLayout, num_envs: int, num_actions: int,
                    asymmetric_critic: bool, actor_obs: list[str] | None = None) -> dict[str, Any]:
    """rsl-rl 5.5's runner config: algorithm, actor and critic (CNNModel when they see an image)."""
    groups = layout.model_groups(asymmetric_critic, actor_obs)

    def model(names: list[str], actor: bool) -> dict[str, Any]:
        cfg: dict[str, Any] = {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": list(hp.hidden_dims),
                               "activation": "elu", "obs_normalization": hp.obs_normalization}
        if layout.has_images(names):
            conv = {"output_channels": list(hp.cnn_channels), "kernel_size": list(hp.cnn_kernels),
                    "stride": list(hp.cnn_strides), "activation": "elu"}
            if hp.image_encoder == "keypoints":
                cfg.update(class_name="skillforge.plugins.learners.ppo.models:KeypointCNNModel", keypoint_cfg=conv)
            else:
                cfg.update(class_name="rsl_rl.models:CNNModel", cnn_cfg={**conv, "flatten": True})
        if actor:
            cfg["distribution_cfg"] = {"class_name": "rsl_rl.modules:GaussianDistribution",
                                       "init_std": hp.init_std, "std_type": "scalar"}
        return cfg

    share = hp.share_cnn and layout.has_images(groups["actor"]) and layout.has_images(groups["critic"])
    return {
        "num_steps_per_env": hp.rollout_steps // num_envs,
        "save_interval": 10**9,  # rsl-rl's own saves are off (SkillforgeRunner.save); ours follow save_every
        "check_for_nan": True,
        "logger": "tensorboard",
        "obs_groups": copy.deepcopy(groups),
        "algorithm": {
            "class_name": "rsl_rl.algorithms:PPO", "num_learning_epochs": hp.num_epochs,
            "num_mini_batches": num_mini_batches(hp), "clip_param": hp.clip_param, "gamma": hp.gamma,
            "lam": hp.lam, "value_loss_coef": hp.value_loss_coef, "entropy_coef": hp.entropy_coef,
            "learning_rate": hp.learning_rate, "max_grad_norm": hp.max_grad_norm, "use_clipped_value_loss": True,
            "schedule": hp.schedule, "desired_kl": hp.desired_kl, "optimizer": "adam", "share_cnn_encoders": share,
        },
        "actor": model(groups["actor"], actor=True),
        "critic": model(groups["critic"], actor=False),
    }


def process_ranks() -> tuple[int, int, int]:
    """(rank, local rank, world size) from torchrun's environment; (0, 0, 1) outside it."""
    return int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0")), int(os.getenv("WORLD_SIZE", "1"))


def resolve_device(device: str, local_rank: int) -> str:
    """``auto`` is the local GPU when there is one; under torchrun a GPU must be ``cuda:LOCAL_RANK``."""
    import torch

    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    return f"cuda:{local_rank}" if device == "cuda" else device
