"""Registers the example's task, reward and skill: the whole surface a plugin touches."""

from __future__ import annotations

from skillforge import hookimpl


def make_brick_course(config, *, robot, reward=None, reward_name: str = ""):
    from brick_course.env import BrickCourseEnv

    return BrickCourseEnv(config, robot, reward, reward_name)


@hookimpl
def skillforge_register_tasks(registrar):
    from brick_course.config import BrickCourseConfig

    registrar.add("brick_course", make_brick_course, BrickCourseConfig,
                  "lay a brick from the pallet at the end of a course", robot="iiwa14", reward="brick_alignment")


@hookimpl
def skillforge_register_rewards(registrar):
    from brick_course.reward import BrickAlignment, BrickAlignmentConfig

    registrar.add("brick_alignment", BrickAlignment, BrickAlignmentConfig,
                  "minus the brick's distance and yaw error to its slot, plus a laying bonus")


@hookimpl
def skillforge_register_skills(registrar):
    from brick_course.skill import TapDown, TapDownConfig

    registrar.add("tap_down", TapDown, TapDownConfig, "press the held brick into its bed", positional=("depth",))
