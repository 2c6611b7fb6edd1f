"""Built-in rewards: a sparse success reward and a dense distance reward."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from skillforge.hooks import hookimpl


@dataclass(kw_only=True)
class SparseSuccessConfig:
    value: float = field(default=1.0, metadata={"help": "reward on the step the task succeeds"})


class SparseSuccess:
    """1 (or ``value``) when the task reports success, else 0."""

    requires = ("success",)

    def __init__(self, config: SparseSuccessConfig) -> None:
        self.config = config

    def __call__(self, quantities: dict[str, Any]) -> float:
        return self.config.value if quantities["success"] else 0.0


@dataclass(kw_only=True)
class NegativeDistanceConfig:
    scale: float = field(default=1.0, metadata={"help": "reward = -scale * distance (+ bonus on success)"})
    success_bonus: float = field(default=1.0, metadata={"help": "added on the step the task succeeds"})


class NegativeDistance:
    """Dense shaping: minus the distance the task reports, plus a bonus on success."""

    requires = ("distance", "success")

    def __init__(self, config: NegativeDistanceConfig) -> None:
        self.config = config

    def __call__(self, quantities: dict[str, Any]) -> float:
        bonus = self.config.success_bonus if quantities["success"] else 0.0
        return -self.config.scale * float(quantities["distance"]) + bonus


@hookimpl
def skillforge_register_rewards(registrar) -> None:
    registrar.add("sparse_success", SparseSuccess, SparseSuccessConfig, "1 on success, 0 otherwise")
    # the grasping paper's reward is the same sparse signal; its own name keeps run configs readable
    registrar.add("sparse_lift", SparseSuccess, SparseSuccessConfig, "1 when an object is lifted and held, else 0")
    registrar.add("negative_distance", NegativeDistance, NegativeDistanceConfig,
                  "minus the task's distance to its goal, plus a success bonus")
