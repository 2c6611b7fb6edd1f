"""The reach task's config: where targets appear, when it counts as reached, how far an action moves."""

from __future__ import annotations

from dataclasses import dataclass, field

from skillforge.env import TaskConfig
from skillforge.fields import valid
from skillforge.scene import CameraConfig


@dataclass(kw_only=True)
class ReachConfig(TaskConfig):
    target_low: tuple[float, float, float] = field(default=(0.45, -0.25, 0.25),
                                                   metadata={"help": "lower corner of the target box (m, world)"})
    target_high: tuple[float, float, float] = field(default=(0.70, 0.25, 0.55),
                                                    metadata={"help": "upper corner of the target box (m, world)"})
    success_radius: float = field(default=0.02, metadata=valid("success when the TCP is this close (m)", above=0))
    action_scale: float = field(default=0.04, metadata=valid("metres of TCP motion per unit action", above=0))
    yaw_scale: float = field(default=0.2, metadata=valid("radians of tool yaw per unit action", at_least=0))
    camera: CameraConfig = field(default_factory=CameraConfig)
