"""``learner.anchor_weight``: PPO from a trained actor, held near what it started from.

PPO on top of a DAgger member raised the held-out tools but lost a tool the imitation had (docs/lab/ppo-on-dagger.md:
the hammer 85 → 68 %). The anchor adds ``weight × mean((μ(o) − μ₀(o))²)`` to each minibatch's loss, μ₀ the
actor as ``learner.init`` loaded it, frozen: with a fixed, shared std that is the KL from the initial policy up to
a constant factor, so PPO moves the actor only where the returns pay for the distance.

Every run from ``learner.init`` reports that distance as its ``anchor`` loss, so a run shows how far PPO took the
actor from where it began; it enters the loss only with a weight above 0.

rsl-rl 5.x has one slot for an extra actor loss on the minibatch, its mirror loss (``PPO.symmetry``): the anchor
takes that slot, so the two cannot be combined (we use no symmetry).
"""

from __future__ import annotations

import copy
from typing import Any

import torch
from torch import nn


class ActorAnchor:
    """Duck-types rsl-rl's ``Symmetry`` with no augmentation and the anchor as its mirror loss."""

    use_data_augmentation = False

    def __init__(self, reference: nn.Module, weight: float) -> None:
        self.reference = reference.eval()
        for parameter in self.reference.parameters():
            parameter.requires_grad_(False)
        self.mirror_loss_coeff = float(weight)
        self.use_mirror_loss = weight > 0  # rsl-rl adds the loss only then; it logs it either way

    def augment_batch(self, batch: Any, original_batch_size: int) -> None:
        """Nothing to add: the anchor reads the minibatch as it is."""

    def compute_loss(self, actor: nn.Module, batch: Any, original_batch_size: int) -> torch.Tensor:
        """The actor's mean is the one PPO's update computed on this minibatch just before (its Gaussian's first
        parameter, with its graph): only the frozen reference runs a forward here."""
        with torch.no_grad():
            reference = self.reference(batch.observations[:original_batch_size])
        mean = actor.output_distribution_params[0][:original_batch_size]
        distance = nn.functional.mse_loss(mean, reference)
        return distance if self.use_mirror_loss else distance.detach()


def attach_anchor(alg: Any, init_state: dict[str, torch.Tensor], weight: float) -> ActorAnchor:
    """Anchors ``alg``'s actor to the network ``init_state`` loads (the same whether the run starts or resumes)."""
    if getattr(alg, "symmetry", None) is not None:
        raise ValueError("learner.anchor_weight uses rsl-rl's mirror-loss slot, which a symmetry config holds already")
    reference = copy.deepcopy(alg.get_policy())
    reference.load_state_dict(init_state, strict=True)
    alg.symmetry = anchor = ActorAnchor(reference, weight)
    return anchor


def rename_anchor_loss(losses: dict[str, float]) -> dict[str, float]:
    """rsl-rl reports the slot's loss as ``symmetry``; it is the anchor's."""
    return {("anchor" if key == "symmetry" else key): value for key, value in losses.items()}
