"""Plain records passed to the tracing hooks: the tracer needs nothing else from the env."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np


@dataclass(kw_only=True)
class EpisodeStart:
    """Sent after a reset. ``model``/``data`` let a tracer draw the scene's geometry and poses."""

    episode: int
    global_step: int
    model: mujoco.MjModel
    data: mujoco.MjData
    traced_bodies: tuple[str, ...]  # body names whose poses are worth recording
    images: dict[str, np.ndarray] = field(default_factory=dict)  # camera name -> HxWx3 uint8
    info: dict[str, Any] = field(default_factory=dict)
    control_dt: float = 0.0  # simulated seconds per step (0: unknown, no sim_time timeline)
    label: str = ""  # what this episode is, for a person reading the trace ("case drill (drills), seed 10003")
    viewpoint: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None  # the task's (eye, target)


@dataclass(kw_only=True)
class StepRecord:
    """One env step. ``data`` is the simulation state after the step."""

    episode: int
    step: int  # index inside the episode, from 0
    global_step: int  # index over the whole run, from 0
    model: mujoco.MjModel
    data: mujoco.MjData
    traced_bodies: tuple[str, ...]
    action: np.ndarray
    reward: float
    success: bool
    terminated: bool
    truncated: bool
    images: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    action_names: tuple[str, ...] = ()  # one per action entry (empty: a0, a1, ...)
    state_names: tuple[str, ...] = ()  # the robot's state entries: joints/<j>, tcp/x, ..., gripper
    state: np.ndarray | None = None


@dataclass(kw_only=True)
class EpisodeEnd:
    episode: int
    global_step: int
    episode_return: float
    length: int
    success: bool
    criterion: str = ""  # what judged success when not the task's own check (a skills run's learner.success)


@dataclass(kw_only=True)
class SkillStart:
    skill: str  # registered name, e.g. "move_to"
    path: str  # position in the composition tree, e.g. "ep0/sequence/2/close_gripper"
    global_step: int
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(kw_only=True)
class SkillEnd:
    skill: str
    path: str
    global_step: int
    outcome: str  # "success" | "failure" | "timeout"
    reason: str = ""
    duration_steps: int = 0
    duration_s: float = 0.0


@dataclass(kw_only=True)
class TrainingLog:
    """A learner's progress at one optimisation step: curves and, optionally, pictures of what it makes.

    ``images`` maps a name (``source``, ``translation``, ...) to uint8 ``(H, W, 3)`` or ``(k, H, W, 3)``; a stack
    of k is shown side by side, so that the same k examples line up across names.
    """

    step: int
    scalars: dict[str, float] = field(default_factory=dict)
    images: dict[str, np.ndarray] = field(default_factory=dict)
