"""Where a training episode of the learned segment starts: a reverse curriculum along the demonstrated way in.

Episodes start a share of the way along the scripted expert's learned segment (``task.start_spread``'s
reference-state starts), drawn uniformly from [low, spread]. The low end starts at ``spread``, the far end where
the least is left to do, and moves back to 0 at one of two paces:

- ``episodes``: at a fixed pace, over the env's first ``task.start_curriculum`` episodes;
- ``seated``: a stage (``task.start_stage`` of the way) at a time, once at least half of the last
  ``WINDOW`` episodes that started within a stage of the low end ended in the seat (``task.release=seat``), and a
  stage forward again once at most ``FORWARD_RATE`` of them did (so that a lucky window, which a policy seating a
  third of them passes about one time in six, does not ratchet the starts back past what it can do). A
  seat ends the segment, so this is the episode's end that the learner already sees as its done flag; the env's
  success flag (installed and still) is never read. With ``task.start_curriculum`` too, the low end never moves
  faster than the fixed pace would.

With ``task.start_frontier`` a share of the draws is taken within a stage of the low end, the rest from the whole
range: drawn uniformly, only ``stage / (spread - low)`` of the starts fall there (7 % at 0.3 of the way), so the
seated pace waits ever longer for its window as the low end moves back, and the policy practises the part it is
learning least often (docs/lab/tile-rl.md, session 14).

Each env worker keeps its own curriculum; its state travels with a resumed run (``TileEnv.resume_state``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

WINDOW = 16  # frontier episodes judged together
RATE = 0.5  # the share of them that must have ended in the seat before the low end moves back
FORWARD_RATE = 0.125  # at most this share of them seated: the low end moves forward a stage again


@dataclass
class StartCurriculum:
    spread: float
    episodes: int = 0  # the fixed pace's length (0: none)
    pace: str = "episodes"
    stage: float = 0.05
    frontier_share: float = 0.0  # the share of draws taken within a stage of the low end (the rest: [low, spread])
    starts: int = 0  # training episodes started so far
    stages: int = 0  # stages the seated pace has moved back
    frontier: deque = field(default_factory=lambda: deque(maxlen=WINDOW))  # seated or not, frontier episodes

    def low(self) -> float:
        """The range's low end now."""
        fixed = self.spread * max(0.0, 1.0 - self.starts / self.episodes) if self.episodes else 0.0
        seated = max(0.0, self.spread - self.stage * self.stages) if self.pace == "seated" else 0.0
        return max(fixed, seated)

    def draw(self, rng: np.random.Generator) -> float:
        """The next training episode's start share (and one more start counted)."""
        if self.spread <= 0:
            return 0.0
        low = self.low()
        if self.frontier_share > 0 and rng.random() < self.frontier_share:
            share = float(rng.uniform(low, min(low + self.stage, self.spread)))
        else:
            share = float(rng.uniform(low, self.spread))
        self.starts += 1
        return share

    def ended(self, share: float, seated: bool) -> None:
        """A training episode that started at ``share`` ended, in the seat or not."""
        if self.pace != "seated" or share > self.low() + self.stage:
            return
        self.frontier.append(bool(seated))
        if len(self.frontier) < WINDOW:
            return
        if sum(self.frontier) >= RATE * WINDOW and self.low() > 0:
            self.stages += 1
            self.frontier.clear()
        elif sum(self.frontier) <= FORWARD_RATE * WINDOW and self.stages > 0:
            self.stages -= 1
            self.frontier.clear()

    def state(self) -> dict[str, Any]:
        return {"starts": self.starts, "stages": self.stages, "frontier": list(self.frontier)}

    def restore(self, state: dict[str, Any]) -> None:
        self.starts, self.stages = int(state["starts"]), int(state["stages"])
        self.frontier = deque((bool(s) for s in state["frontier"]), maxlen=WINDOW)
