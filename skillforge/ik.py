"""Inverse kinematics of the tool site with mink: a few damped QP steps on the MuJoCo model.

Each iteration solves one small QP (mink + daqp, ~0.1 ms): a frame task on the tool, a weak
posture task toward home (it picks one arm among the redundant ones), joint position limits and
per-iteration joint velocity limits (a trust region that keeps steps from overshooting). Finger
joints are frozen by an equality constraint. From home, ~94% of random reachable targets converge
in a median of 6 iterations; up to three restarts from perturbed seeds caught the rest (300 of 300).

Example:
    >>> ik = InverseKinematics(IIWA14, model, RobotConfig())
    >>> result = ik.solve(home, target_pos, top_down_rotation(0.3))
    >>> result.converged, result.position_error
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from skillforge.errors import IKError, RobotModelError
from skillforge.geometry import rotation_angle
from skillforge.robot import RobotConfig, RobotDescription


@dataclass(frozen=True)
class IKResult:
    """The best joint positions found and how far their tool pose is from the target."""

    q_arm: np.ndarray  # (n_arm,), always within the joint limits
    position_error: float  # m
    orientation_error: float  # rad
    iterations: int  # QP steps taken, restarts included
    converged: bool  # both errors under the config's tolerances


class InverseKinematics:
    """Solves for arm joint positions that put the tool site at a pose given in the robot base frame."""

    def __init__(
        self,
        description: RobotDescription,
        model: mujoco.MjModel,
        config: RobotConfig,
        *,
        step_time: float = 0.5,
        restarts: int = 3,
        seed: int = 0,
    ) -> None:
        """``step_time`` (s) scales the per-iteration velocity limit; ``restarts`` bounds the re-seeded tries."""
        self.description = description
        self.model = model
        self.config = config
        self.step_time = step_time
        self.restarts = restarts
        self._rng = np.random.default_rng(seed)
        self._qpos_adr = _joint_addresses(model, description, description.arm_joints, "qposadr")
        finger_dofs = _joint_addresses(model, description, description.finger_joints, "dofadr")
        self._site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, description.tool_site)
        if self._site_id < 0:
            raise RobotModelError(
                f"robot '{description.name}': tool site '{description.tool_site}' is not in the model"
            )
        self.lower = model.jnt_range[_joint_ids(model, description.arm_joints), 0].copy()
        self.upper = model.jnt_range[_joint_ids(model, description.arm_joints), 1].copy()

        self.configuration = mink.Configuration(model)
        self._base_pos, base_rot = _base_pose(model, self.configuration.data, description.base_body)
        self._base_rot_t = base_rot.T
        self._world_from_base = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(base_rot), self._base_pos)
        self.frame_task = mink.FrameTask(
            frame_name=description.tool_site, frame_type="site", position_cost=1.0, orientation_cost=1.0
        )
        self.posture_task = mink.PostureTask(model, cost=config.ik_posture_cost)
        self.posture_task.set_target(self.full_q(np.asarray(description.home_qpos, dtype=float)))
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, dict(zip(description.arm_joints, description.max_joint_velocity))),
        ]
        self.constraints = [mink.DofFreezingTask(model, dof_indices=finger_dofs.tolist())] if len(finger_dofs) else []

    @property
    def n_arm(self) -> int:
        return len(self._qpos_adr)

    def full_q(self, q_arm: np.ndarray) -> np.ndarray:
        """The model's ``qpos`` with the arm at ``q_arm`` and everything else at ``qpos0``."""
        q = self.model.qpos0.copy()
        q[self._qpos_adr] = q_arm
        return q

    def forward(self, q_arm: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Tool position (3,) and rotation (3, 3) in the base frame, by MuJoCo: what IK measures against."""
        self.configuration.update(self.full_q(np.asarray(q_arm, dtype=float)))
        return self._tool_pose()

    def solve(
        self,
        q_arm_start: npt.ArrayLike,
        target_pos: npt.ArrayLike,
        target_rot: npt.ArrayLike,
        *,
        max_iterations: int | None = None,
        restarts: int | None = None,
        posture: npt.ArrayLike | None = None,
        posture_cost: float | None = None,
    ) -> IKResult:
        """Joint positions putting the tool at ``target_pos`` (3,) / ``target_rot`` (3, 3), base frame.

        Starts from ``q_arm_start`` (clipped into the limits); when that does not converge within
        ``max_iterations`` (default: the config's), retries from up to ``restarts`` (default: the
        constructor's) perturbed seeds and keeps the best. Pass ``restarts=0`` to stay on the start's
        branch, as a controller must to avoid jumps. ``posture`` (arm joints) is what the weak posture task
        pulls toward instead of the home pose, for tasks whose tool works far from home (pointing up, say);
        ``posture_cost`` its weight against the tool pose's 1 (default the robot config's ``ik_posture_cost``).
        """
        target_pos, target_rot = self._check_target(target_pos, target_rot)
        q_start = np.asarray(q_arm_start, dtype=float)
        if q_start.shape != (self.n_arm,) or not np.all(np.isfinite(q_start)):
            raise IKError(f"IK start {q_start.tolist()} is not {self.n_arm} finite joint positions")
        iterations = self.config.ik_max_iterations if max_iterations is None else max_iterations
        in_base = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(target_rot), target_pos)
        self.frame_task.set_target(self._world_from_base @ in_base)
        home = np.asarray(self.description.home_qpos, dtype=float)
        self.posture_task.set_target(self.full_q(home if posture is None else np.asarray(posture, dtype=float)))
        self.posture_task.set_cost(self.config.ik_posture_cost if posture_cost is None else posture_cost)

        seed = np.clip(q_start, self.lower, self.upper)
        best: tuple[float, np.ndarray, float, float] | None = None  # (score, q, position, orientation error)
        total = 0
        for attempt in range((self.restarts if restarts is None else restarts) + 1):
            q, pos_err, rot_err, steps = self._descend(seed, target_pos, target_rot, iterations)
            total += steps
            score = pos_err + 0.1 * rot_err  # ranks failed attempts: 0.1 rad counts like 1 cm
            if best is None or score < best[0]:
                best = (score, q, pos_err, rot_err)
            if self._converged(pos_err, rot_err):
                break
            seed = self._perturbed_seed(q_start, attempt)
        assert best is not None
        _, q, pos_err, rot_err = best
        return IKResult(q, pos_err, rot_err, total, self._converged(pos_err, rot_err))

    # ---- internals ----------------------------------------------------------------------
    def _check_target(self, target_pos: npt.ArrayLike, target_rot: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        pos = np.asarray(target_pos, dtype=float)
        rot = np.asarray(target_rot, dtype=float)
        if pos.shape != (3,) or rot.shape != (3, 3):
            raise IKError(f"IK target must be a position (3,) and a rotation (3, 3); got {pos.shape} and {rot.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))):
            raise IKError(f"IK target {pos.tolist()} / {rot.tolist()} is not finite; check the caller for NaN")
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0.0:
            raise IKError(f"IK target rotation {rot.round(4).tolist()} is not a rotation matrix")
        return pos, rot

    def _descend(
        self, q_arm: np.ndarray, target_pos: np.ndarray, target_rot: np.ndarray, iterations: int
    ) -> tuple[np.ndarray, float, float, int]:
        """Damped QP steps from ``q_arm`` until converged or out of iterations."""
        configuration = self.configuration
        configuration.update(self.full_q(q_arm))
        tasks = [self.frame_task, self.posture_task]
        pos, rot = self._tool_pose()
        pos_err, rot_err = float(np.linalg.norm(pos - target_pos)), rotation_angle(rot, target_rot)
        steps = 0
        while steps < iterations and not self._converged(pos_err, rot_err):
            try:
                velocity = mink.solve_ik(
                    configuration, tasks, self.step_time, solver="daqp", damping=self.config.ik_damping,
                    limits=self.limits, constraints=self.constraints,
                )
            except mink.NoSolutionFound:
                break  # keep the last feasible configuration
            configuration.integrate_inplace(velocity, self.step_time)
            steps += 1
            pos, rot = self._tool_pose()
            pos_err, rot_err = float(np.linalg.norm(pos - target_pos)), rotation_angle(rot, target_rot)
        q = np.clip(configuration.data.qpos[self._qpos_adr], self.lower, self.upper)
        return q, pos_err, rot_err, steps

    def _tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        data = self.configuration.data
        pos, rot = data.site_xpos[self._site_id], data.site_xmat[self._site_id].reshape(3, 3)
        base_rot, base_pos = self._base_rot_t, self._base_pos
        return base_rot @ (pos - base_pos), base_rot @ rot

    def _converged(self, pos_err: float, rot_err: float) -> bool:
        return pos_err <= self.config.ik_position_tolerance and rot_err <= self.config.ik_orientation_tolerance

    def _perturbed_seed(self, q_start: np.ndarray, attempt: int) -> np.ndarray:
        """Seeds that wander further from the start with each restart, kept off the limits."""
        scale = 0.3 * (attempt + 1)
        seed = q_start + self._rng.normal(0.0, scale, size=self.n_arm)
        return np.clip(seed, self.lower * 0.95, self.upper * 0.95)


def _joint_ids(model: mujoco.MjModel, names: tuple[str, ...]) -> np.ndarray:
    return np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names], dtype=int)


def _joint_addresses(
    model: mujoco.MjModel, description: RobotDescription, names: tuple[str, ...], kind: str
) -> np.ndarray:
    ids = _joint_ids(model, names)
    for name, joint_id in zip(names, ids):
        if joint_id < 0:
            raise RobotModelError(
                f"robot '{description.name}': joint '{name}' is not in the model; fix the description"
            )
    table = model.jnt_qposadr if kind == "qposadr" else model.jnt_dofadr
    return table[ids].astype(int)


def _base_pose(model: mujoco.MjModel, data: mujoco.MjData, base_body: str) -> tuple[np.ndarray, np.ndarray]:
    """Position and rotation of the base body in the model's world (identity when it sits at the origin)."""
    body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base_body)
    if body_id < 0:
        raise RobotModelError(f"base body '{base_body}' is not in the model; fix the description's base_body")
    return data.xpos[body_id].copy(), data.xmat[body_id].reshape(3, 3).copy()
