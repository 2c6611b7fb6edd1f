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


@hookimpl
def skillforge_register_skills(registrar) -> None:
    from skillforge.tasks.tile.skills import PickTile, PickTileConfig, Release, ReleaseConfig

    registrar.add("pick_tile", PickTile, PickTileConfig, "tile: pick the tile off its cart and carry it under the "
                  "target cell, tilted for threading (the IK expert's plan); the learned segment starts there")
    registrar.add("release", Release, ReleaseConfig, "tile: the cup lets go, the tool backs off; done when the tile "
                  "is installed")
