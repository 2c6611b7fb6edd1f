"""Rewards for lifting tasks: the paper's sparse reward and a documented dense shaping of it.

``sparse_lift`` (registered with the other sparse reward in ``builtin.py``) is what the paper trains
with: 1 when an object is grasped and lifted, else 0. ``shaped_lift`` adds per-step terms a grasp task publishes, so early learning sees a gradient:

    r = -w_approach * distance + w_grasp * grasped + w_lift * min(lift_height / lift_target, 1)
        + success_bonus * success

``distance`` is the TCP's distance to the nearest target object (m), ``grasped`` whether the closed
jaw touches a target with both fingers, ``lift_height`` how far the highest target rose above where
it rested (m). On the grasp tasks the last three are non-zero only on the grasp step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from skillforge.hooks import hookimpl


@dataclass(kw_only=True)
class ShapedLiftConfig:
    approach_weight: float = field(default=0.5, metadata={"help": "per metre of TCP distance to the nearest object"})
    grasp_weight: float = field(default=0.25, metadata={"help": "when the closed jaw holds a target object"})
    lift_weight: float = field(default=0.25, metadata={"help": "times the lift progress, lift_height / lift_target"})
    lift_target: float = field(default=0.2, metadata={"help": "lift height at which the lift term saturates (m)"})
    success_bonus: float = field(default=1.0, metadata={"help": "when the object ends lifted and held"})


class ShapedLift:
    """Dense shaping: approach the nearest object, grasp it, lift it; the success bonus dominates."""

    requires = ("distance", "grasped", "lift_height", "success")

    def __init__(self, config: ShapedLiftConfig) -> None:
        self.config = config

    def __call__(self, quantities: dict[str, Any]) -> float:
        c = self.config
        lift = min(max(float(quantities["lift_height"]), 0.0) / c.lift_target, 1.0) if c.lift_target > 0 else 0.0
        return (-c.approach_weight * float(quantities["distance"]) + c.grasp_weight * float(quantities["grasped"])
                + c.lift_weight * lift + c.success_bonus * float(quantities["success"]))


@hookimpl
def skillforge_register_rewards(registrar) -> None:
    registrar.add("shaped_lift", ShapedLift, ShapedLiftConfig,
                  "approach distance, grasp and lift height shaping plus a success bonus")
