"""Cartesian control of the tool: small position and yaw steps in, joint targets for MuJoCo out.

The controller keeps a target tool pose (world frame, tool pointing straight down), moves it by
each command and solves IK warm-started from the measured joints, so the joint targets stay on the
arm's current branch and MuJoCo's position actuators only ever see small steps. When a target
cannot be reached, the target is pulled back to the pose IK did reach, so it never winds up outside
the workspace.

Example:
    >>> controller = CartesianController(robot, bounds=((0.3, -0.3, 0.02), (0.8, 0.3, 0.6)))
    >>> controller.reset(q_arm)
    >>> data.ctrl[arm_actuators] = controller.command(q_arm, np.array([0.01, 0.0, 0.0]), 0.0)
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from skillforge.errors import ActionError
from skillforge.geometry import top_down_rotation, wrap_angle, yaw_of
from skillforge.ik import IKResult
from skillforge.robot import Robot


class CartesianController:
    """Turns tool deltas (world frame) into arm joint targets through top-down IK."""

    def __init__(
        self,
        robot: Robot,
        *,
        bounds: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
        max_iterations: int = 20,
    ) -> None:
        """``bounds`` (low (3,), high (3,)) clip the target position, world frame.

        ``max_iterations`` caps the IK steps a command may take (small deltas need 1-3).
        """
        self.robot = robot
        self.max_iterations = max_iterations
        self.low: np.ndarray | None = None if bounds is None else np.asarray(bounds[0], dtype=float)
        self.high: np.ndarray | None = None if bounds is None else np.asarray(bounds[1], dtype=float)
        self.target_pos = np.zeros(3)  # world frame
        self.target_yaw = 0.0
        self.last_result: IKResult | None = None
        self.reset(robot.home_qpos)

    def tool_pose(self, q_arm: npt.ArrayLike) -> tuple[np.ndarray, float]:
        """Tool position (world frame) and yaw at ``q_arm``."""
        pos, rot = self.robot.kinematics.tool_pose(q_arm)
        return pos + self.robot.base_pos, yaw_of(rot)

    def reset(self, q_arm: npt.ArrayLike) -> None:
        """Make the current tool pose (and yaw) the target."""
        pos, yaw = self.tool_pose(q_arm)
        self.set_target(pos, yaw)
        self.last_result = None

    def set_target(self, pos: npt.ArrayLike, yaw: float) -> None:
        """Set the target tool position (world frame, clipped to the bounds) and yaw."""
        pos = np.asarray(pos, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)) or not np.isfinite(yaw):
            raise ActionError(f"controller target {pos.tolist()}, yaw {yaw} is not a finite position (3,) and yaw")
        self.target_pos = self._clip(pos)
        self.target_yaw = wrap_angle(float(yaw))

    def command(self, q_arm: npt.ArrayLike, dpos: npt.ArrayLike, dyaw: float) -> np.ndarray:
        """Move the target by ``dpos`` (m, world) and ``dyaw`` (rad); return joint targets (n_arm,)."""
        dpos = np.asarray(dpos, dtype=float)
        if dpos.shape != (3,) or not np.all(np.isfinite(dpos)) or not np.isfinite(dyaw):
            raise ActionError(f"controller command {dpos.tolist()}, dyaw {dyaw} is not a finite delta (3,) and yaw")
        self.set_target(self.target_pos + dpos, self.target_yaw + float(dyaw))
        result = self.robot.ik.solve(
            q_arm,
            self.target_pos - self.robot.base_pos,
            top_down_rotation(self.target_yaw),
            max_iterations=self.max_iterations,
            restarts=0,  # a restart may jump to another arm branch: never do that under control
        )
        if not result.converged:  # anti-windup: hold the target where the arm got to
            self.set_target(*self.tool_pose(result.q_arm))
        self.last_result = result
        return result.q_arm

    def _clip(self, pos: np.ndarray) -> np.ndarray:
        if self.low is None or self.high is None:
            return pos
        return np.clip(pos, self.low, self.high)


class PoseController:
    """Turns tool pose deltas (position and rotation vector, world frame) into arm joint targets through IK.

    The full-orientation sibling of :class:`CartesianController`, for tasks that tilt the tool (a tile
    passed up through a ceiling grid): the target pose moves by each command, IK is warm-started from
    the measured joints, and an unreachable target is pulled back to the pose IK reached.
    """

    def __init__(self, robot: Robot, *, max_iterations: int = 20, posture: npt.ArrayLike | None = None,
                 posture_cost: float | None = None) -> None:
        """``posture`` (arm joints): the IK's weak pull (weight ``posture_cost``, default the robot config's), when
        the task works far from the robot's home pose; a task may change both between episodes."""
        self.robot = robot
        self.max_iterations = max_iterations
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        self.posture_cost = posture_cost
        self.target_pos = np.zeros(3)  # world frame
        self.target_rot = np.eye(3)  # world frame, columns: tool x, y, z (approach axis)
        self.last_result: IKResult | None = None
        self.reset(robot.home_qpos)

    def tool_pose(self, q_arm: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Tool position (world frame) and rotation matrix at ``q_arm``."""
        pos, rot = self.robot.kinematics.tool_pose(q_arm)
        return pos + self.robot.base_pos, np.asarray(rot)

    def reset(self, q_arm: npt.ArrayLike) -> None:
        """Make the current tool pose the target."""
        self.target_pos, self.target_rot = self.tool_pose(q_arm)
        self.last_result = None

    def command(self, q_arm: npt.ArrayLike, dpos: npt.ArrayLike, drot: npt.ArrayLike) -> np.ndarray:
        """Move the target by ``dpos`` (m) and rotate it by the rotation vector ``drot`` (rad), both world frame;
        return joint targets (n_arm,)."""
        dpos, drot = np.asarray(dpos, dtype=float), np.asarray(drot, dtype=float)
        if dpos.shape != (3,) or drot.shape != (3,) or not (np.all(np.isfinite(dpos)) and np.all(np.isfinite(drot))):
            raise ActionError(f"pose command {dpos.tolist()}, {drot.tolist()} is not two finite 3-vectors")
        from scipy.spatial.transform import Rotation

        self.target_pos = self.target_pos + dpos
        self.target_rot = Rotation.from_rotvec(drot).as_matrix() @ self.target_rot
        result = self.robot.ik.solve(q_arm, self.target_pos - self.robot.base_pos, self.target_rot,
                                     max_iterations=self.max_iterations, restarts=0, posture=self.posture,
                                     posture_cost=self.posture_cost)
        if not result.converged:  # anti-windup: hold the target where the arm got to
            self.target_pos, self.target_rot = self.tool_pose(result.q_arm)
        self.last_result = result
        return result.q_arm
