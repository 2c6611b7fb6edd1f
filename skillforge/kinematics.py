"""Forward kinematics, Jacobians and gravity of a robot description, computed by Pinocchio.

Pinocchio reads the same MJCF MuJoCo simulates, so the analytic model and the simulator agree
(tool pose to 1e-15 m, gravity and mass matrix to 1e-13 over random configurations). Everything here takes the arm's joint positions only and returns quantities in the
robot base frame; finger joints sit at 0 unless given.

Example:
    >>> kin = PinocchioKinematics(IIWA14)
    >>> pos, rot = kin.tool_pose(kin.neutral())
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from skillforge.errors import RobotModelError
from skillforge.robot import RobotDescription


class PinocchioKinematics:
    """Analytic kinematics and dynamics of the arm, with one cached Pinocchio ``Data``."""

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        path = str(description.mjcf_path)
        try:
            self.model: pin.Model = pin.buildModelFromMJCF(path)
        except Exception as exc:  # Pinocchio raises bare RuntimeErrors with multi-line text
            first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise RobotModelError(f"robot '{description.name}': Pinocchio cannot read {path}: {first_line}") from exc
        self.data: pin.Data = self.model.createData()
        self._q = pin.neutral(self.model)
        self.arm_q_idx = self._joint_q_indices(description.arm_joints)
        self.arm_v_idx = self._joint_v_indices(description.arm_joints)
        self.finger_q_idx = self._joint_q_indices(description.finger_joints)
        self.tool_frame_id = self._frame_id(description.tool_site)
        self._base_inverse = self._base_placement().inverse()
        # The common case (base at the file's origin) skips the base-frame transform.
        self._base_is_origin = self._base_inverse.isIdentity(1e-12)

    # ---- lookups ------------------------------------------------------------------------
    def _joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise RobotModelError(
                f"robot '{self.description.name}': joint '{name}' is not in {self.description.mjcf_path}; "
                "fix the description's joint names"
            )
        return self.model.getJointId(name)

    def _joint_q_indices(self, names: tuple[str, ...]) -> np.ndarray:
        for name in names:
            if self.model.joints[self._joint_id(name)].nq != 1:
                raise RobotModelError(f"robot '{self.description.name}': joint '{name}' is not a 1-dof joint")
        return np.array([self.model.joints[self._joint_id(n)].idx_q for n in names], dtype=int)

    def _joint_v_indices(self, names: tuple[str, ...]) -> np.ndarray:
        return np.array([self.model.joints[self._joint_id(n)].idx_v for n in names], dtype=int)

    def _frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise RobotModelError(
                f"robot '{self.description.name}': frame '{name}' is not in {self.description.mjcf_path}; "
                "fix the description or add the site"
            )
        return self.model.getFrameId(name)

    def _base_placement(self) -> pin.SE3:
        base_id = self._frame_id(self.description.base_body)
        pin.framesForwardKinematics(self.model, self.data, self._q)
        return self.data.oMf[base_id].copy()

    # ---- configuration ------------------------------------------------------------------
    @property
    def n_arm(self) -> int:
        return len(self.arm_q_idx)

    @property
    def lower_limits(self) -> np.ndarray:
        return self.model.lowerPositionLimit[self.arm_q_idx].copy()

    @property
    def upper_limits(self) -> np.ndarray:
        return self.model.upperPositionLimit[self.arm_q_idx].copy()

    def neutral(self) -> np.ndarray:
        """Arm joint positions of Pinocchio's neutral configuration (all zeros for hinges)."""
        return pin.neutral(self.model)[self.arm_q_idx]

    def full_configuration(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None) -> np.ndarray:
        """Pinocchio's full ``q`` from the arm's joints (and the fingers', else 0)."""
        return self._fill(q_arm, q_fingers).copy()

    def _fill(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None) -> np.ndarray:
        """The cached full ``q`` buffer, filled in place (no allocation on the hot path)."""
        q_arm = np.asarray(q_arm, dtype=float)
        if q_arm.shape != (self.n_arm,):
            raise ValueError(
                f"q_arm has shape {q_arm.shape}; robot '{self.description.name}' has {self.n_arm} arm joints"
            )
        q = self._q
        q[self.arm_q_idx] = q_arm
        q[self.finger_q_idx] = 0.0 if q_fingers is None else np.asarray(q_fingers, dtype=float)
        return q

    # ---- kinematics ---------------------------------------------------------------------
    def frame_pose(
        self, frame: str, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of any named frame (body, joint or site) in the base frame."""
        return self._pose(self._frame_id(frame), q_arm, q_fingers)

    def tool_pose(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of the tool site in the base frame."""
        return self._pose(self.tool_frame_id, q_arm, q_fingers)

    def _pose(
        self, frame_id: int, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None
    ) -> tuple[np.ndarray, np.ndarray]:
        pin.forwardKinematics(self.model, self.data, self._fill(q_arm, q_fingers))
        placement = pin.updateFramePlacement(self.model, self.data, frame_id)
        if not self._base_is_origin:
            placement = self._base_inverse * placement
        return placement.translation.copy(), placement.rotation.copy()

    def frame_jacobian(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None) -> np.ndarray:
        """Tool Jacobian (6, n_arm), rows [linear; angular], at the tool, axes of the base frame."""
        q = self._fill(q_arm, q_fingers)
        jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
        jac = jac[:, self.arm_v_idx]
        if not self._base_is_origin:
            rot = self._base_inverse.rotation
            jac = np.vstack([rot @ jac[:3], rot @ jac[3:]])
        return jac

    # ---- dynamics -----------------------------------------------------------------------
    def gravity(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None) -> np.ndarray:
        """Joint torques (n_arm,) that hold the arm still against gravity (MuJoCo's ``qfrc_bias`` at rest)."""
        q = self._fill(q_arm, q_fingers)
        return pin.computeGeneralizedGravity(self.model, self.data, q)[self.arm_v_idx].copy()

    def mass_matrix(self, q_arm: npt.ArrayLike, q_fingers: npt.ArrayLike | None = None) -> np.ndarray:
        """Joint-space inertia (n_arm, n_arm) of the arm joints, armature included."""
        q = self._fill(q_arm, q_fingers)
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle only
        return mass[np.ix_(self.arm_v_idx, self.arm_v_idx)]
