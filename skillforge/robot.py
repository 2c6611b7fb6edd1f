"""The robot interface: a robot plugin supplies a :class:`RobotDescription`, the core does the rest.

A description names the model file and the parts of it the framework needs (arm joints, tool site,
actuators, home pose, gripper). From it the core builds kinematics (Pinocchio), inverse kinematics
(mink) and a Cartesian controller, so a second robot plugs in without touching the core.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import numpy.typing as npt

from skillforge.errors import RobotModelError

if TYPE_CHECKING:
    from skillforge.controller import CartesianController
    from skillforge.ik import InverseKinematics
    from skillforge.kinematics import PinocchioKinematics


GRIPPER_STOP_TOLERANCE = 2e-3  # actuator units: a finger this close to its closed (or open) stop is there


@dataclass(kw_only=True, frozen=True)
class ToolGeometry:
    """Where the tool's working surfaces are, relative to the TCP (``tool_site``), in metres.

    The TCP is the point the IK and every skill steer: for a parallel gripper, midway between the finger
    pads. Its z axis is the approach axis, pointing out of the flange.
    """

    pad_reach: float = 0.0  # how far the pads extend beyond the TCP along the approach axis
    pad_length: float = 0.0  # pad extent along the approach axis
    pad_width: float = 0.0  # pad extent across the closing axis (tool x)
    max_opening: float = 0.0  # distance between the pads fully open
    min_opening: float = 0.0  # distance between the pads fully closed


@dataclass(kw_only=True, frozen=True)
class RobotDescription:
    """Everything the framework must know about one robot model file."""

    name: str
    mjcf_path: Path  # one MJCF holding only the robot (Pinocchio keeps the first body tree)
    arm_joints: tuple[str, ...]
    arm_actuators: tuple[str, ...]  # position actuators, same order as arm_joints
    tool_site: str  # tool centre point; a site, so it is a frame in Pinocchio too
    home_qpos: tuple[float, ...]  # arm joint positions of the home pose
    max_joint_velocity: tuple[float, ...]  # rad/s, same order as arm_joints
    gripper_actuators: tuple[str, ...] = ()
    gripper_open: float = 0.0  # actuator command that opens the gripper
    gripper_closed: float = 0.0  # actuator command that closes it
    gripper_speed: float = 0.0  # actuator units/s the gripper command moves at (0: it jumps to open or closed)
    finger_joints: tuple[str, ...] = ()
    base_body: str = "base"  # the body a scene attaches to its mount frame
    tool: ToolGeometry = field(default_factory=ToolGeometry)

    def gripper_empty(self, opening: float) -> bool:
        """The fingers at their closed stop: the jaws closed on nothing."""
        return abs(opening - self.gripper_closed) < GRIPPER_STOP_TOLERANCE

    def gripper_holding(self, opening: float) -> bool:
        """The fingers neither closed nor fully open: something holds them apart."""
        low, high = sorted((self.gripper_closed, self.gripper_open))
        return low + GRIPPER_STOP_TOLERANCE < opening < high - GRIPPER_STOP_TOLERANCE


@dataclass(kw_only=True)
class RobotConfig:
    """Config every robot plugin accepts; plugins may subclass it to add their own fields."""

    base_pos: tuple[float, float, float] = field(
        default=(0.0, 0.0, 0.0), metadata={"help": "robot base position in the world frame (m)"}
    )
    ik_damping: float = field(default=1e-3, metadata={"help": "Levenberg-Marquardt damping of the IK QP"})
    ik_posture_cost: float = field(default=1e-4, metadata={"help": "weight pulling IK toward the home pose"})
    ik_max_iterations: int = field(default=50, metadata={"help": "IK iterations before giving up"})
    ik_position_tolerance: float = field(default=1e-3, metadata={"help": "IK converged below this (m)"})
    ik_orientation_tolerance: float = field(default=1e-2, metadata={"help": "IK converged below this (rad)"})


class Robot:
    """A robot built from a description: model, kinematics, IK and controller in one place."""

    def __init__(self, description: RobotDescription, config: RobotConfig | None = None) -> None:
        if not Path(description.mjcf_path).is_file():
            raise RobotModelError(
                f"robot '{description.name}': model file {description.mjcf_path} not found; reinstall the plugin"
            )
        self.description = description
        self.config = config or RobotConfig()

    @property
    def name(self) -> str:
        return self.description.name

    @property
    def home_qpos(self) -> np.ndarray:
        return np.asarray(self.description.home_qpos, dtype=float)

    @property
    def base_pos(self) -> np.ndarray:
        return np.asarray(self.config.base_pos, dtype=float)

    def load_spec(self) -> mujoco.MjSpec:
        """A fresh MjSpec of the robot alone, for a scene to attach."""
        return mujoco.MjSpec.from_file(str(self.description.mjcf_path))

    @cached_property
    def model(self) -> mujoco.MjModel:
        """The robot alone, compiled: what IK plans on."""
        return self.load_spec().compile()

    @cached_property
    def kinematics(self) -> PinocchioKinematics:
        from skillforge.kinematics import PinocchioKinematics

        return PinocchioKinematics(self.description)

    @cached_property
    def ik(self) -> InverseKinematics:
        from skillforge.ik import InverseKinematics

        return InverseKinematics(self.description, self.model, self.config)

    def controller(
        self, *, bounds: tuple[npt.ArrayLike, npt.ArrayLike] | None = None, max_iterations: int = 20
    ) -> CartesianController:
        """A fresh Cartesian controller (its own target) sharing this robot's IK; bounds in the world frame."""
        from skillforge.controller import CartesianController

        return CartesianController(self, bounds=bounds, max_iterations=max_iterations)
