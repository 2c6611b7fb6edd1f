"""Registers the ``reach`` task."""

from __future__ import annotations

from skillforge.hooks import hookimpl


def make_reach(config, *, robot, reward=None, reward_name: str = ""):
    from skillforge.tasks.reach.env import ReachEnv

    return ReachEnv(config, robot, reward, reward_name)


@hookimpl
def skillforge_register_tasks(registrar) -> None:
    from skillforge.tasks.reach.config import ReachConfig

    registrar.add("reach", make_reach, ReachConfig, "move the tool centre point to a random target",
                  robot="iiwa14", gym_id="skillforge/Reach-v0")
