"""One demonstration in memory, as a task's demonstrator returns it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Demonstration:
    """What the cameras saw and what really happened, frame by frame, time-normalised to T frames.

    ``truth`` holds per-frame arrays with a leading T axis (poses, pixel positions per view as dicts) and the
    episode's constants; everything in it must be json-serializable once arrays become lists.
    """

    images: dict[str, np.ndarray]  # view -> (T, S, S, 3) uint8: the learning size
    viewing: dict[str, np.ndarray]  # view -> (T, V, V, 3) uint8: for people (MP4); may be empty
    truth: dict[str, Any]
    success: bool  # the demonstrator did the task (judged the way the task judges the robot)
    style: dict[str, Any] = field(default_factory=dict)  # the demonstrator's random choices, for the record

    @property
    def frames(self) -> int:
        return int(next(iter(self.images.values())).shape[0])

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(self.images)


def to_json(value: Any) -> Any:
    """Arrays to lists, numpy scalars to Python, recursively: what json.dumps takes."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_json(v) for v in value]
    return value
