"""Registers the ``tile`` task: install a ceiling tile in a suspended T-bar grid from below."""

from __future__ import annotations

from skillforge.hooks import hookimpl


def make_tile(config, *, robot, reward=None, reward_name: str = ""):
    from skillforge.tasks.tile.env import TileEnv

    return TileEnv(config, robot, reward, reward_name)


@hookimpl
def skillforge_register_tasks(registrar) -> None:
    from skillforge.tasks.tile.config import TileTaskConfig

    registrar.add("tile", make_tile, TileTaskConfig,
                  "install a ceiling tile: tilt it, pass it up through a grid cell, level it, lower it onto the flanges",
                  robot="iiwa14", gym_id="skillforge/Tile-v0")
