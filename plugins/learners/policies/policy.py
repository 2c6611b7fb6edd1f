"""A trained policy for inference: the actor's mean action on a batch of numpy observations."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from rsl_rl.utils import resolve_class
from tensordict import TensorDict

from skillforge.errors import CheckpointError, ConfigError
from skillforge.plugins.learners.policies.checkpoint import load_state_or_raise, read_checkpoint
from skillforge.plugins.learners.policies.networks import comparable
from skillforge.plugins.learners.policies.observations import ObservationLayout, layout_from_description

ENSEMBLE_RULES = ("mean", "medoid")  # how an ensemble's members act as one (EnsembleActor)


class TrainedPolicy:
    """``act(obs)`` -> actions, deterministic (the Gaussian's mean; the env clips to its bounds).

    ``config`` is the resolved config dict of the run that trained it, ``iteration`` its iterations, ``view``
    what shaped its images (``ImageView``) and ``card`` where it came from: learner, versions, commit,
    members and, for a shipped file, its evaluation table (``skillforge show pretrained:NAME`` prints it).
    """

    def __init__(self, actor: torch.nn.Module, layout: ObservationLayout, meta: dict[str, Any], device: str,
                 source: str = "") -> None:
        self.actor = actor.eval()
        self.layout = layout
        self.meta = meta
        self.config: dict[str, Any] | None = meta.get("config")
        self.iteration = int(meta["iteration"])
        self.view: dict[str, Any] = meta.get("view") or {}
        self.device = device
        self.source = source

    @property
    def card(self) -> dict[str, Any]:
        meta = self.meta
        members = meta.get("members") or []
        return {
            "source": self.source, "learner": meta.get("learner"), "iterations": self.iteration,
            "env_steps": meta.get("env_steps"), "members": len(members) or 1,
            "ensemble_rule": meta.get("ensemble_rule") if members else None,
            "task": (self.config or {}).get("select", {}).get("task"), "view": self.view,
            "provenance": meta.get("provenance") or {"note": f"written before provenance was recorded "
                                                             f"({meta.get('legacy_format', 'format 1')})"},
            "exported_from": meta.get("exported_from"), "exported_by": meta.get("export_provenance"),
            "deployed_with": meta.get("deployed_with"), "evaluation": meta.get("evaluation"),
        }

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Actions for a batch (leading dimension = envs); one env's observation gives one action."""
        try:
            batched = self.layout.is_batched(obs)
            if not batched:
                obs = {k: np.asarray(v)[None] for k, v in obs.items()}
            td = self.layout.to_tensordict(obs, self.device)
        except ConfigError as exc:
            raise ConfigError(f"policy {self.source}: {exc}") from exc
        with torch.inference_mode():
            actions = self.actor(td).to("cpu", torch.float32).numpy()
        return actions if batched else actions[0]


class EnsembleActor(torch.nn.Module):
    """Several actors acting as one, each member's action clipped to [-1, 1] first (the tasks' action bounds,
    which the env clips to anyway), so no one member's large mean outweighs the others.

    ``mean`` averages the members' actions. ``medoid`` takes, per env, the one member action nearest the others
    (least summed distance): where members aim at different grasps, it takes one of them instead of a
    point between them that may hold nothing.
    """

    def __init__(self, members: list[torch.nn.Module], rule: str = "mean") -> None:
        super().__init__()
        if rule not in ENSEMBLE_RULES:
            raise ConfigError(f"ensemble rule {rule!r} is not one of {', '.join(ENSEMBLE_RULES)}")
        self.members = torch.nn.ModuleList(members)
        self.rule = rule

    def forward(self, obs: TensorDict) -> torch.Tensor:
        actions = torch.stack([member(obs).clamp(-1.0, 1.0) for member in self.members])  # members, envs, dims
        if self.rule == "mean":
            return actions.mean(dim=0)
        per_env = actions.transpose(0, 1)  # envs, members, dims
        summed = torch.cdist(per_env, per_env).sum(dim=-1)  # envs, members
        nearest = summed.argmin(dim=-1)
        return per_env[torch.arange(per_env.shape[0]), nearest]


def build_actor(model_cfg: dict[str, Any], layout: ObservationLayout, device: str) -> torch.nn.Module:
    """The actor network of an rsl-rl config (as stored in a checkpoint), freshly initialized."""
    actor_class, actor_kwargs = resolve_class(comparable(model_cfg["actor"]))
    return actor_class(layout.zeros(), model_cfg["obs_groups"], "actor", model_cfg["num_actions"],
                       **actor_kwargs).to(device)


def _current_class_names(cfg: dict[str, Any]) -> dict[str, Any]:
    """Format-1 files name the keypoint model by its old module (``learners.policies.models``)."""
    name = str(cfg.get("class_name", ""))
    if name.startswith("skillforge.plugins.learners.ppo.models:"):
        cfg = {**cfg, "class_name": name.replace(".ppo.models:", ".policies.models:")}
    return cfg


def load_policy(path: Path, device: str = "cpu", payload: Any = None, source: str = "") -> TrainedPolicy:
    """The policy of a policy file; a file of several members (``export`` with several runs) acts with their
    mean action, or by the rule it was exported with (``EnsembleActor``)."""
    device = "cuda" if device == "auto" and torch.cuda.is_available() else ("cpu" if device == "auto" else device)
    payload = read_checkpoint(path, device, for_training=False, payload=payload)
    meta = payload["skillforge"]
    # what the actor reads, not all its training env observed: the tile policy, which reads proprioception only,
    # then acts in a task with other cameras (an observation entry per camera) as it did in its own
    layout = layout_from_description(meta["spaces"]).only(meta["model"]["obs_groups"]["actor"])
    states = payload.get("member_state_dicts") or [payload["actor_state_dict"]]
    actors = [build_actor(meta["model"], layout, device) for _ in states]
    for actor, state in zip(actors, states, strict=True):
        load_state_or_raise(actor, state, path, "policy")
    try:
        actor = actors[0] if len(actors) == 1 else EnsembleActor(actors, meta.get("ensemble_rule", "mean"))
    except ConfigError as exc:  # a file written by something else: name it, and the fix
        raise CheckpointError(f"{path}: {exc}; export its members again (policies/export.py --rule)") from exc
    return TrainedPolicy(actor, layout, meta, device, source=source or str(path))
