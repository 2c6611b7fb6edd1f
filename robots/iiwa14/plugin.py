"""Registers the ``iiwa14`` robot: a KUKA LBR iiwa 14 R820 with a parallel-jaw gripper."""

from __future__ import annotations

from skillforge.hooks import hookimpl
from skillforge.robot import Robot, RobotConfig


def make_iiwa14(config: RobotConfig) -> Robot:
    from skillforge.robots.iiwa14 import IIWA14

    return Robot(IIWA14, config)


@hookimpl
def skillforge_register_robots(registrar) -> None:
    registrar.add("iiwa14", make_iiwa14, RobotConfig,
                  "KUKA LBR iiwa 14 R820 (7 axes) with a two-finger parallel gripper")
