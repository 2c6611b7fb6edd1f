"""``learner.init``: a learner's actor starts from a trained policy instead of at random.

PPO starts from a DAgger run, say, and DAgger from a shipped policy to go on imitating on a wider object family.
The policy's network must be the one ``learner.actor`` describes (same encoder, layers, observation
groups), or the weights cannot load; a mismatch is refused before the run directory exists, with the
overrides that match. The loaded actor keeps its weights and normalizer and gets ``learner.actor.init_std``
as its std, so PPO explores around what was imitated; PPO's critic starts fresh.
"""

from __future__ import annotations

from typing import Any, Protocol

import torch

from skillforge.errors import CheckpointError
from skillforge.plugins.learners.policies.checkpoint import read_checkpoint, resolve_checkpoint
from skillforge.plugins.learners.policies.config import ActorConfig
from skillforge.plugins.learners.policies.networks import actor_model, comparable
from skillforge.plugins.learners.policies.observations import ObservationLayout, layout_from_description


def read_init(config: InitKeys, layout: ObservationLayout, num_actions: int,
              learner: str = "the learner") -> dict[str, torch.Tensor]:
    """The actor state ``learner.init`` names, checked against this run's actor; raises a one-line error."""
    path = resolve_checkpoint(str(config.init))
    payload = read_checkpoint(path, for_training=False)
    meta = payload["skillforge"]
    states = payload.get("member_state_dicts")
    if states is not None:
        member = config.init_member
        if member is None or not 0 <= member < len(states):
            raise CheckpointError(f"learner.init={config.init} is an ensemble of {len(states)} members and {learner} "
                                  f"trains one actor; choose one with learner.init_member=0..{len(states) - 1}")
        state = states[member]
    else:
        if config.init_member not in (None, 0):
            raise CheckpointError(f"learner.init={config.init} is one actor, not an ensemble; drop "
                                  f"learner.init_member={config.init_member}")
        state = payload["actor_state_dict"]
    wanted = actor_model(config.actor, layout, num_actions)
    have = meta["model"]
    if have["obs_groups"]["actor"] != wanted["obs_groups"]["actor"] or layout_from_description(meta["spaces"]) != layout:
        raise CheckpointError(f"learner.init={config.init} observes {', '.join(have['obs_groups']['actor'])} and this "
                              f"task {', '.join(wanted['obs_groups']['actor'])} (or their shapes differ); use the task "
                              f"keys it was trained with (skillforge show {config.init} prints them)")
    differ = _differences(have["actor"], wanted["actor"])
    if differ:
        fix = _overrides(meta)
        raise CheckpointError(f"learner.init={config.init} has another actor network ({', '.join(differ)}); "
                              f"match it with {fix}" if fix else f"learner.init={config.init} has another actor "
                              f"network ({', '.join(differ)})")
    return state


class InitKeys(Protocol):
    """What ``read_init`` reads of a learner's config (``PPOConfig`` and ``DaggerConfig`` have them)."""

    init: str | None
    init_member: int | None
    actor: ActorConfig


def _differences(have: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    skip = {"distribution_cfg"}  # the std is ours to set
    keys = sorted((set(have) | set(wanted)) - skip)
    return [key for key in keys if comparable(have.get(key)) != comparable(wanted.get(key))]


def _overrides(meta: dict[str, Any]) -> str:
    """The ``learner.actor.*`` overrides of the policy's own training config, where it recorded one."""
    actor = (meta.get("learner_config") or {}).get("actor")
    if not isinstance(actor, dict):
        return ""
    shown = {k: v for k, v in actor.items() if k != "init_std" and v is not None}
    return " ".join(f"learner.actor.{k}={_cli(v)}" for k, v in shown.items())


def _cli(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ",".join(str(v) for v in value) + "]"
    return str(value).lower() if isinstance(value, bool) else str(value)


def load_init(actor: torch.nn.Module, state: dict[str, torch.Tensor], init_std: float) -> None:
    """The policy's weights into rsl-rl's fresh actor, then its std set for exploration."""
    actor.load_state_dict(state, strict=True)
    with torch.no_grad():
        actor.distribution.std_param.fill_(init_std)  # networks.model_cfg: a Gaussian with a scalar std
