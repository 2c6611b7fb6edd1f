"""The tile task's own skills: ``pick_tile`` (the IK expert's pick and carry) and ``release`` (the cup lets go).

With the built-in ``policy`` and ``retreat`` they compose the whole installation at runtime::

    pick_tile > policy(checkpoint=pretrained:tile-install) > release > retreat

``pick_tile`` ends with the tile held tilted under the target cell and starts the task's learned segment there
(``TileEnv.begin_segment``): the policy's steps, its time limit and ``task.release=at_end`` count from that point,
as in its training episodes (``task.start=under_cell``). ``retreat`` moves down, away from the ceiling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skillforge.fields import setting
from skillforge.skills.base import Outcome, Skill, SkillConfig, SkillResult

HELD_PHASES = ("lift", "aside", "carry")  # the expert's phases with the tile on the cup, up to the carry's end


@dataclass(kw_only=True)
class PickTileConfig(SkillConfig):
    max_steps: int = setting(400, "control steps before the skill times out (the pick and carry take ~130)")


class PickTile(Skill):
    """Up to the tile on its cart, the cup on, out through the cart's open side and, in joint space, to under the
    target cell with the tile tilted for threading: the scripted expert's plan up to the end of its carry."""

    name = "pick_tile"

    def check_start(self, ex):
        task = ex.task
        if not hasattr(task, "begin_segment") or getattr(task, "task_name", "") != "tile":
            return "pick_tile works in task=tile only"
        if task.in_segment:
            return "the tile is already held under the cell (task.start=under_cell)"
        expert = task.scripted_expert
        if expert.carry_end() < 0 or not expert.complete:
            return f"no carry to the target cell can be planned in this context ({expert.failed_at or 'no plan'})"
        return None

    def begin(self, ex):
        self.expert = ex.task.scripted_expert
        self.end = self.expert.carry_end()

    def step(self, ex):
        ex.act(ex.task.expert_action())

    def finished(self, ex):
        if self.expert.index > self.end:
            ex.task.begin_segment()
            return SkillResult(Outcome.SUCCESS, "the tile is held under the target cell")
        if self.expert.phase in HELD_PHASES and not ex.task.suction_on:
            return SkillResult(Outcome.FAILURE, "the cup lost the tile")
        return None


@dataclass(kw_only=True)
class ReleaseConfig(SkillConfig):
    max_steps: int = setting(40, "control steps before the skill times out")
    back_off: float = setting(0.05, "how far the tool backs off, 1 cm a step, while the tile settles (m)")


class Release(Skill):
    """The cup lets go and the tool backs off a little; a success once the task says the tile is installed (on
    the target cell's flanges, level, centred and still for the success time)."""

    name = "release"

    def begin(self, ex):
        self.start = ex.tcp()
        self.away = ex.task.retreat_direction()

    def step(self, ex):
        travelled = float(np.dot(ex.tcp() - self.start, self.away))
        target = ex.tcp() + (0.01 * self.away if travelled < self.config.back_off else 0.0)
        ex.control(target, None, gripper_closed=False)

    def finished(self, ex):
        quantities = ex.last_info.get("quantities") or ex.task.quantities()
        if quantities["success"]:
            return SkillResult(Outcome.SUCCESS, f"installed, still for {quantities['still_s']:.2f} s")
        return None
