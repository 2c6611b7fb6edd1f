"""The actor network both learners train, as a typed config (``learner.actor.*``) and as rsl-rl's model config.

rsl-rl builds the networks (``MLPModel``, ``CNNModel``, or ``models.KeypointCNNModel`` for the keypoint
encoder) from a plain dict; this module makes that dict from an :class:`ActorConfig`, so that ppo and
dagger build the same actor from the same keys, and a policy one of them trained loads into the other.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from skillforge.plugins.learners.policies.config import ActorConfig

if TYPE_CHECKING:
    from skillforge.plugins.learners.policies.observations import ObservationLayout

def model_cfg(actor: ActorConfig, layout: ObservationLayout, groups: list[str], hidden_dims: list[int],
              distribution: bool) -> dict[str, Any]:
    """rsl-rl's config of one network over ``groups``: a CNN model when they hold an image, else an MLP."""
    cfg: dict[str, Any] = {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": list(hidden_dims),
                           "activation": "elu", "obs_normalization": actor.obs_normalization}
    if layout.has_images(groups):
        conv = {"output_channels": list(actor.cnn_channels), "kernel_size": list(actor.cnn_kernels),
                "stride": list(actor.cnn_strides), "activation": "elu"}
        if actor.image_encoder == "keypoints":
            cfg.update(class_name="skillforge.plugins.learners.policies.models:KeypointCNNModel", keypoint_cfg=conv)
        else:
            cfg.update(class_name="rsl_rl.models:CNNModel", cnn_cfg={**conv, "flatten": True})
    if distribution:
        cfg["distribution_cfg"] = {"class_name": "rsl_rl.modules:GaussianDistribution",
                                   "init_std": actor.init_std, "std_type": "scalar"}
    return cfg


def actor_model(actor: ActorConfig, layout: ObservationLayout, num_actions: int,
                critic_groups: list[str] | None = None) -> dict[str, Any]:
    """What a policy file stores as ``model`` and :func:`policy.build_actor` reads: the actor's rsl-rl config,
    the observation groups and the number of actions."""
    groups = layout.model_groups(asymmetric_critic=False, actor_obs=actor.observations)["actor"]
    return {"actor": model_cfg(actor, layout, groups, actor.hidden_dims, distribution=True),
            "obs_groups": {"actor": groups, "critic": critic_groups or groups}, "num_actions": num_actions}


def comparable(cfg: Any) -> Any:
    """A stored model config as plain lists and today's class names (format-1 files name the keypoint model by
    its old module), so that two configs compare equal when they build the same network."""
    if isinstance(cfg, str):
        return cfg.replace(".ppo.models:", ".policies.models:")
    if isinstance(cfg, dict):
        return {k: comparable(v) for k, v in cfg.items()}
    if isinstance(cfg, (list, tuple)):
        return [comparable(v) for v in cfg]
    return cfg
