"""What a task may offer beyond the gymnasium API, declared as runtime-checkable Protocols.

The core asks ``isinstance(task, Protocol)`` instead of probing for attributes, so what a task
must implement to get the scripted learner, DAgger, ``skillforge eval`` groups or composed skills
is written down here, once, and ``skillforge show task=NAME`` can say which a task has.
docs/DESIGN.md has the table of which built-in task implements which.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from skillforge.demos.recording import Demonstration
    from skillforge.robot import Robot


@runtime_checkable
class ExpertTask(Protocol):
    """A scripted expert that solves the task from the simulator's state.

    Called by: the ``scripted`` learner (every step of an episode) and the ``dagger`` learner (as the
    label of every observation, in the env worker processes). When: after ``reset`` or ``step``, for the
    state just observed. Returns: an action in the task's own action space. ``expert_skill`` names the
    span each scripted episode is traced as (e.g. ``top_down_grasp``).
    """

    expert_skill: str

    def expert_action(self) -> np.ndarray: ...


@dataclass(frozen=True)
class EvalCase:
    """One condition ``skillforge eval`` runs its trials in: ``env.reset(seed=..., options=options)``."""

    name: str  # a row of the table (an object, a view...)
    group: str  # the row's group (a category, a view...); the table also sums per group
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EvalPlan:
    """The cases of an evaluation and what to call them in the table (``per_object``, ``per_category``)."""

    cases: tuple[EvalCase, ...]
    case_kind: str = "case"
    group_kind: str = "group"
    description: str = ""  # what the cases are drawn from, for the table's title (e.g. "objects tools")


@runtime_checkable
class EvaluationCases(Protocol):
    """The conditions a policy is judged in, one table row each (grasp: one object of the set per case).

    Called by: ``skillforge eval``, once, before the trials. Returns an :class:`EvalPlan`; trial ``t`` of
    every case resets with seed ``seed + t`` and the case's options, and counts ``info["success"]`` of its
    last step. A task without it is evaluated as one case, ``all``.
    """

    def evaluation_cases(self) -> EvalPlan: ...


@runtime_checkable
class SkillControl(Protocol):
    """The surface composed skills drive: a tool centre point under Cartesian control, and named places.

    Called by: the skill executor, once per control period of a primitive skill (``move_to``, ``lift``...).
    ``control_step`` moves the TCP (the point midway between the finger pads, ``RobotDescription``
    states where the pads are) toward a world target through the robot's IK for one control period;
    ``locate(name)`` returns a world point for a name of ``locatable()`` and nothing else. Every
    :class:`skillforge.env.RobotTaskEnv` implements it; a task adds names by overriding ``locations``.
    """

    robot: Robot

    def control_step(self, target_pos: np.ndarray, yaw: float | None = None, gripper_closed: bool | None = None,
                     max_step: float = 0.03) -> None: ...

    def tcp_pos(self) -> np.ndarray: ...

    def gripper_opening(self) -> float: ...

    def locate(self, name: str) -> np.ndarray: ...

    def locatable(self) -> list[str]: ...

    def observe(self) -> Any: ...

    def quantities(self) -> dict[str, Any]: ...


@runtime_checkable
class ApproachYaws(Protocol):
    """Tool yaws for named things: how to turn the jaw to grasp or to set down what it holds.

    Called by: ``move_to(above=NAME)`` (``grasp_yaw``) and ``place(at=NAME)`` (``place_yaw``) when no
    ``yaw=`` is given. Returns: a world yaw in radians, or None to keep the current one.
    """

    def grasp_yaw(self, name: str) -> float | None: ...

    def place_yaw(self, name: str) -> float | None: ...


@runtime_checkable
class ImageView(Protocol):
    """Which of the task's config values shape the images a policy sees (cameras, image size...).

    Called by: learners when they save a policy (the view goes into the file), and the ``policy`` skill
    and ensembles, which refuse a policy trained on another view. Returns: dotted config keys -> values.
    """

    def view_config(self) -> dict[str, Any]: ...


@runtime_checkable
class Demonstrates(Protocol):
    """A demonstrator that is not the robot (a person's hands, say) performs the task on camera.

    Called by: ``skillforge demos`` (in its worker processes) and learners from video, once per context.
    When: right after ``reset(seed=...)``, whose context (scene, colours, cameras) the demonstration is in; it
    leaves the state changed, so reset again before acting. Returns a
    :class:`skillforge.demos.recording.Demonstration`: ``frames`` time-normalised images per view of the task's
    cameras at its image size, the same at ``viewing_size`` (0: none) for people, and per-frame ground truth.
    ``rng`` draws the demonstrator's own variation (its pace, its path).
    """

    def demonstrate(self, frames: int, viewing_size: int, rng: np.random.Generator) -> Demonstration: ...


@runtime_checkable
class Retreats(Protocol):
    """Which way is away from what the tool just handled, when that is not up (a tile pressed up into a ceiling).

    Called by: the ``retreat`` skill, once when it begins. Returns: a world unit vector.
    """

    def retreat_direction(self) -> np.ndarray: ...


CAPABILITIES: dict[str, tuple[type, str]] = {
    "expert": (ExpertTask, "learner=scripted and learner=dagger"),
    "evaluation_cases": (EvaluationCases, "skillforge eval tables per case and group"),
    "skill_control": (SkillControl, "learner=skills and every built-in skill"),
    "approach_yaws": (ApproachYaws, "move_to(above=) and place(at=) turn the jaw by themselves"),
    "image_view": (ImageView, "policies checked against the view they were trained on"),
    "demonstrates": (Demonstrates, "skillforge demos: demonstration videos by a demonstrator other than the robot"),
    "retreats": (Retreats, "retreat moves away along the task's own direction instead of up"),
}


def capabilities_of(task: object) -> dict[str, bool]:
    """Which of :data:`CAPABILITIES` ``task`` (an env's ``unwrapped``) implements."""
    return {name: isinstance(task, protocol) for name, (protocol, _) in CAPABILITIES.items()}
