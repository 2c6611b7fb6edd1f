"""``tile_oracle``: the tile task's dense ground-truth reward, the yardstick beside the rewards learned from video.

    r = progress_weight * progress + installed_weight * installed + success_bonus * success

``progress`` (in [0, 1]) is the task's oracle of how near the tile is to resting level and centred on the target
cell's flanges (``TileEnv._progress``), ``installed`` whether it rests there within the success tolerances now,
``success`` whether it stayed so for the success time after the cup let go. It reads the simulator's state, which
a robot learning from video never sees: a run with it shows what the learned reward gives away.

``difference`` (on by default) rewards the change of ``progress`` from the step before instead of its value. The
plain sum was gamed (docs/lab/tile-rl.md): a success ends the episode, so a tile held flat under the grid for 80
steps at 0.44 a step out-earned installing it; as a difference the episode's progress total is its last step's
minus its first's, whenever it ends.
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
    difference: bool = setting(True, "reward the change of progress from the step before (the first step: from the "
                                     "episode's start), so "
                                     "that lingering near the goal earns nothing over reaching it; false: progress "
                                     "itself every step")


class TileOracle:
    requires = ("progress", "installed", "success")

    def __init__(self, config: TileOracleConfig) -> None:
        self.config = config
        self._previous: float | None = None  # the last step's progress (difference)

    def __call__(self, quantities: dict[str, Any]) -> float:
        """The plain form: progress itself, whatever ``difference`` says (it needs the episode's steps)."""
        c = self.config
        return c.progress_weight * float(quantities["progress"]) + self._events(quantities)

    def _events(self, quantities: dict[str, Any]) -> float:
        c = self.config
        return c.installed_weight * float(quantities["installed"]) + c.success_bonus * float(quantities["success"])

    # ---- an episode's steps (skillforge.reward.ObservationReward; the observation is not read) ------------------
    def start_episode(self, first_observation: Any, max_steps: int) -> None:
        self._previous = None

    def observe_start(self, quantities: dict[str, Any], observation: Any) -> None:
        """The progress before the first action: the first step's change is counted from it."""
        self._previous = float(quantities["progress"])

    def score(self, quantities: dict[str, Any], observation: Any, step: int) -> float:
        if not self.config.difference:
            return self(quantities)
        progress = float(quantities["progress"])
        previous, self._previous = self._previous, progress
        change = 0.0 if previous is None else progress - previous
        return self.config.progress_weight * change + self._events(quantities)


@hookimpl
def skillforge_register_rewards(registrar) -> None:
    registrar.add("tile_oracle", TileOracle, TileOracleConfig,
                  "the tile task's dense ground truth (progress, installed, success): the learned rewards' yardstick")
