"""``tile_oracle``: the tile task's dense ground-truth reward, the yardstick beside the rewards learned from video.

    r = progress_weight * progress + installed_weight * installed + success_bonus * success

``progress`` (in [0, 1]) is the task's oracle of how near the tile is to resting level and centred on the target
cell's flanges (``TileEnv._progress``), ``installed`` whether it rests there within the success tolerances now,
``success`` whether it stayed so for the success time after the cup let go. It reads the simulator's state, which
a robot learning from video never sees: a run with it shows what the learned reward gives away.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from skillforge.fields import setting
from skillforge.hooks import hookimpl


@dataclass(kw_only=True)
class TileOracleConfig:
    progress_weight: float = setting(1.0, "per unit of the task's progress oracle (0 far, 1 resting on the flanges)")
    installed_weight: float = setting(0.5, "while the tile rests on the target cell's flanges within tolerance")
    success_bonus: float = setting(5.0, "on the step the installation succeeds (it ends the episode)")


class TileOracle:
    requires = ("progress", "installed", "success")

    def __init__(self, config: TileOracleConfig) -> None:
        self.config = config

    def __call__(self, quantities: dict[str, Any]) -> float:
        c = self.config
        return (c.progress_weight * float(quantities["progress"]) + c.installed_weight * float(quantities["installed"])
                + c.success_bonus * float(quantities["success"]))


@hookimpl
def skillforge_register_rewards(registrar) -> None:
    registrar.add("tile_oracle", TileOracle, TileOracleConfig,
                  "the tile task's dense ground truth (progress, installed, success): the learned rewards' yardstick")
