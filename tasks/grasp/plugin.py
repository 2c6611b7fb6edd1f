"""Registers the ``grasp`` task: top-down grasping of objects in a tray (a MuJoCo KukaDiverseObjectEnv)."""

from __future__ import annotations

from pathlib import Path

from skillforge.hooks import hookimpl


def make_grasp(config, *, robot, reward=None, reward_name: str = ""):
    from skillforge.tasks.grasp.env import GraspEnv

    return GraspEnv(config, robot, reward, reward_name)


def upgrade(section):
    from skillforge.tasks.grasp.config import upgrade as upgrade_section

    return upgrade_section(section)


@hookimpl
def skillforge_register_tasks(registrar) -> None:
    from skillforge.tasks.grasp.config import GraspConfig

    registrar.add("grasp", make_grasp, GraspConfig, "pick an object out of a tray with a top-down grasp and lift it",
                  robot="iiwa14", reward="sparse_lift", gym_id="skillforge/Grasp-v0",
                  presets=Path(__file__).parent / "presets", learner_defaults=Path(__file__).parent / "learner_defaults",
                  upgrade=upgrade)
