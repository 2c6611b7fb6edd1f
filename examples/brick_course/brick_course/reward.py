"""A custom reward plugin: dense shaping for laying a brick (a few dozen lines is all a reward needs)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(kw_only=True)
class BrickAlignmentConfig:
    distance_weight: float = field(default=2.0, metadata={"help": "reward lost per metre from the slot"})
    yaw_weight: float = field(default=0.5, metadata={"help": "reward lost per radian of yaw error"})
    success_bonus: float = field(default=10.0, metadata={"help": "added on the step the brick is laid"})


class BrickAlignment:
    """Minus the brick's distance and yaw error to its slot, plus a bonus when it is laid and released."""

    requires = ("distance", "yaw_error", "success")  # checked against the task when the run is built

    def __init__(self, config: BrickAlignmentConfig) -> None:
        self.config = config

    def __call__(self, q: dict[str, Any]) -> float:
        c = self.config
        shaped = -c.distance_weight * q["distance"] - c.yaw_weight * q["yaw_error"]
        return shaped + (c.success_bonus if q["success"] else 0.0)
