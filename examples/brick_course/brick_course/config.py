"""The brick-course task's config: a typed dataclass; every field is a `task.*` override."""

from __future__ import annotations

from dataclasses import dataclass, field

from skillforge.env import TaskConfig
from skillforge.scene import CameraConfig


@dataclass(kw_only=True)
class BrickCourseConfig(TaskConfig):
    max_steps: int = field(default=120, metadata={"help": "steps before an episode is truncated"})
    brick_size: tuple[float, float, float] = field(
        default=(0.215, 0.065, 0.1025), metadata={"help": "brick length, width, height (m); laid on its side"})
    brick_mass: float = field(default=2.0, metadata={"help": "kg (a solid clay brick)"})
    pallet_pos: tuple[float, float] = field(default=(0.55, -0.25), metadata={"help": "pallet centre (m)"})
    pallet_jitter: float = field(default=0.03, metadata={"help": "random brick offset on the pallet (m)"})
    yaw_jitter: float = field(default=0.3, metadata={"help": "random brick yaw on the pallet (rad)"})
    course_start: tuple[float, float] = field(default=(0.55, 0.05), metadata={"help": "first laid brick (m)"})
    laid_bricks: int = field(default=1, metadata={"help": "bricks already in the course"})
    joint: float = field(default=0.01, metadata={"help": "mortar joint between bricks (m)"})
    tolerance: float = field(default=0.02, metadata={"help": "success: brick centre within this of its slot (m)"})
    yaw_tolerance: float = field(default=0.15, metadata={"help": "success: brick yaw within this (rad)"})
    action_scale: float = field(default=0.03, metadata={"help": "metres of TCP motion per unit action"})
    camera: CameraConfig = field(default_factory=lambda: CameraConfig(pos=(1.3, -0.9, 1.0), lookat=(0.5, 0.0, 0.1)))
