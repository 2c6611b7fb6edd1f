"""Observation spaces as rsl-rl observation groups: uint8 images for a CNN, everything else as vectors.

rsl-rl's ``CNNModel`` reads 4-D groups (B, C, H, W) as images and 2-D groups (B, D) as vectors, so a
uint8 H×W×C Box becomes a float (C, H, W) group in [0, 1] and any other Box a flat float32 group.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import torch
from tensordict import TensorDict

from skillforge.errors import ConfigError

PRIVILEGED = "privileged"  # the group only an asymmetric critic sees


@dataclass(frozen=True)
class Group:
    """One observation entry: its key, whether it is an image, and its shape as the model sees it."""

    name: str
    image: bool
    shape: tuple[int, ...]  # (C, H, W) for images, (D,) for vectors
    space_ndim: int  # dimensions of one env's entry in the space (3 for an HxWxC image)


@dataclass(frozen=True)
class ObservationLayout:
    """How a Dict observation space maps to rsl-rl groups, and the conversion of a batch."""

    groups: tuple[Group, ...]

    @classmethod
    def from_space(cls, space: gymnasium.Space) -> ObservationLayout:
        entries = space.spaces.items() if isinstance(space, gymnasium.spaces.Dict) else [("obs", space)]
        groups = []
        for name, sub in entries:
            if not isinstance(sub, gymnasium.spaces.Box):
                raise ConfigError(f"observation '{name}' is a {type(sub).__name__}; the ppo learner takes "
                                  "a Dict of Box entries (uint8 HxWxC images, float vectors)")
            if sub.dtype == np.uint8 and len(sub.shape) == 3:
                h, w, c = sub.shape
                groups.append(Group(name, True, (c, h, w), 3))
            else:
                groups.append(Group(name, False, (int(np.prod(sub.shape)),), len(sub.shape)))
        return cls(tuple(groups))

    @property
    def names(self) -> list[str]:
        return [g.name for g in self.groups]

    def model_groups(self, asymmetric_critic: bool, actor_obs: list[str] | None = None) -> dict[str, list[str]]:
        """rsl-rl's ``obs_groups``: by default the actor never sees ``privileged``; the critic may."""
        unknown = [n for n in actor_obs or [] if n not in self.names]
        if unknown:
            raise ConfigError(f"learner.actor.observations names {', '.join(unknown)}; the task observes {', '.join(self.names)}")
        if actor_obs:
            critic = list(dict.fromkeys([*actor_obs, *([PRIVILEGED] if asymmetric_critic and PRIVILEGED in self.names
                                                     else [])]))
            return {"actor": list(actor_obs), "critic": critic}
        actor = [n for n in self.names if n != PRIVILEGED]
        if not actor:
            raise ConfigError(f"the observation has only a '{PRIVILEGED}' group; the actor needs another one")
        critic = actor + ([PRIVILEGED] if asymmetric_critic and PRIVILEGED in self.names else [])
        return {"actor": actor, "critic": critic}

    def only(self, names: list[str]) -> ObservationLayout:
        """The groups named, in this layout's order: what one model (the actor, say) reads."""
        return ObservationLayout(tuple(g for g in self.groups if g.name in names))

    def has_images(self, names: list[str]) -> bool:
        return any(g.image for g in self.groups if g.name in names)

    def to_tensordict(self, obs: dict[str, np.ndarray], device: str | torch.device = "cpu") -> TensorDict:
        """A batch of numpy observations (leading dimension = envs) as model input."""
        out: dict[str, torch.Tensor] = {}
        batch = None
        for g in self.groups:
            if g.name not in obs:
                raise ConfigError(f"observation has no '{g.name}' entry (expected {', '.join(self.names)})")
            array = np.asarray(obs[g.name])
            batch = array.shape[0]
            if g.image:  # the float conversion copies, so shared-memory buffers are never aliased
                tensor = torch.from_numpy(np.ascontiguousarray(array))
                out[g.name] = tensor.permute(0, 3, 1, 2).to(torch.float32).div_(255.0).contiguous()
            else:
                out[g.name] = torch.tensor(array.reshape(batch, -1), dtype=torch.float32)
        return TensorDict(out, batch_size=[batch or 0]).to(device)

    def zeros(self, batch: int = 1) -> TensorDict:
        """A dummy batch, for building models without an env."""
        return TensorDict({g.name: torch.zeros(batch, *g.shape) for g in self.groups}, batch_size=[batch])

    def is_batched(self, obs: dict[str, np.ndarray]) -> bool:
        """True when ``obs`` has a leading env dimension."""
        g = self.groups[0]
        if g.name not in obs:
            raise ConfigError(f"observation has no '{g.name}' entry (expected {', '.join(self.names)})")
        return np.ndim(obs[g.name]) == g.space_ndim + 1


def describe_spaces(observation_space: gymnasium.Space, action_space: gymnasium.Space) -> dict[str, Any]:
    """Plain data (for a checkpoint loaded with ``weights_only=True``) naming both spaces."""

    def box(space: gymnasium.Space) -> dict[str, Any]:
        if not isinstance(space, gymnasium.spaces.Box):
            return {"type": type(space).__name__}
        low, high = np.asarray(space.low, dtype=float), np.asarray(space.high, dtype=float)
        uniform = low.size and np.all(low == low.flat[0]) and np.all(high == high.flat[0])
        return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
                "low": float(low.flat[0]) if uniform else low.tolist(),
                "high": float(high.flat[0]) if uniform else high.tolist()}

    entries = (observation_space.spaces.items() if isinstance(observation_space, gymnasium.spaces.Dict)
               else [("obs", observation_space)])
    return {"observation": {name: box(sub) for name, sub in entries}, "action": box(action_space)}


def layout_from_description(spaces: dict[str, Any]) -> ObservationLayout:
    """The layout of a checkpoint's observation space, without building its env."""
    groups = []
    for name, entry in spaces["observation"].items():
        shape = tuple(entry["shape"])
        if entry["dtype"] == "uint8" and len(shape) == 3:
            groups.append(Group(name, True, (shape[2], shape[0], shape[1]), 3))
        else:
            groups.append(Group(name, False, (int(np.prod(shape)),), len(shape)))
    return ObservationLayout(tuple(groups))


def space_mismatch(saved: dict[str, Any], current: dict[str, Any]) -> str | None:
    """A short description of how two space summaries differ in shapes or dtypes, or None."""
    for part in ("observation", "action"):
        a, b = saved[part], current[part]
        if part == "action":
            a, b = {"action": a}, {"action": b}
        if set(a) != set(b):
            return f"{part} keys {sorted(a)} vs {sorted(b)}"
        for key in a:
            was, now = (a[key].get("dtype"), a[key].get("shape")), (b[key].get("dtype"), b[key].get("shape"))
            if was != now:
                return f"'{key}' was {was[0]}{was[1]}, is {now[0]}{now[1]}"
    return None
