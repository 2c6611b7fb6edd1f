"""A custom skill: tap the held brick down into the mortar bed until it stops sinking."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from skillforge.skills.base import Outcome, Skill, SkillConfig, SkillResult


@dataclass(kw_only=True)
class TapDownConfig(SkillConfig):
    depth: float = field(default=0.01, metadata={"help": "how far below the current TCP to press (m)"})
    max_steps: int = field(default=15, metadata={"help": "control steps before the skill times out"})


class TapDown(Skill):
    """Press straight down by ``depth``; succeeds once the TCP has stopped moving (the brick is bedded)."""

    name = "tap_down"

    def check_start(self, ex):
        return None if ex.task.gripper_holding() else "the gripper holds nothing to tap"

    def begin(self, ex):
        self.target = ex.tcp() - np.array([0.0, 0.0, self.config.depth])
        self.previous, self.steps = ex.tcp(), 0

    def step(self, ex):
        self.previous = ex.tcp()
        ex.control(self.target, None)
        self.steps += 1

    def finished(self, ex):
        if self.steps >= 2 and np.linalg.norm(ex.tcp() - self.previous) < 5e-4:
            return SkillResult(Outcome.SUCCESS, f"bedded at z={ex.tcp()[2]:.3f} m")
        return None
