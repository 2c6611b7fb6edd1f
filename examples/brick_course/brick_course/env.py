"""The env: a pallet with one brick, a course of laid bricks, and the empty slot at its end."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium
import mujoco
import numpy as np

from brick_course.config import BrickCourseConfig
from skillforge.env import RobotTaskEnv
from skillforge.geometry import wrap_angle, yaw_of_quaternion
from skillforge.scene import CameraConfig, SceneBuilder

PALLET_HEIGHT = 0.10
FOUNDATION_HEIGHT = 0.10


class BrickCourseEnv(RobotTaskEnv):
    """Observation: ``image`` and ``state`` (TCP, gripper, brick pose, slot); action: dx, dy, dz, dyaw, grip."""

    task_name = "brick_course"
    provides = ("success", "distance", "yaw_error", "brick_height")
    expert_skill = "pick_and_lay"  # skillforge.capabilities.ExpertTask: the scripted learner and dagger use it

    def __init__(self, config: BrickCourseConfig, robot, reward=None, reward_name: str = "") -> None:
        super().__init__(config, robot, reward, reward_name)
        self.brick_joint = self.model.joint("brick_free")
        self.brick_body = self.model.body("brick").id
        self.slot = self._slot_position()
        cam = config.camera
        self.observation_space = gymnasium.spaces.Dict({
            "image": gymnasium.spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8),
            "state": gymnasium.spaces.Box(-np.inf, np.inf, (3 + 1 + 4 + 3,), np.float64),
        })
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (5,), np.float32)

    def camera_configs(self) -> list[CameraConfig]:
        return [self.config.camera]

    def _slot_position(self) -> np.ndarray:
        c = self.config
        x, y = c.course_start
        y += c.laid_bricks * (c.brick_size[0] + c.joint)  # the course runs along +y
        return np.array([x, y, FOUNDATION_HEIGHT + c.brick_size[2] / 2])

    def build_scene(self, builder: SceneBuilder) -> None:
        super().build_scene(builder)
        c, world = self.config, builder.spec.worldbody
        half = np.array(c.brick_size) / 2
        box = mujoco.mjtGeom.mjGEOM_BOX
        world.add_geom(name="pallet", type=box, pos=[*c.pallet_pos, PALLET_HEIGHT / 2],
                       size=[0.15, 0.15, PALLET_HEIGHT / 2], rgba=[0.6, 0.45, 0.3, 1])
        length = (c.laid_bricks + 1) * (c.brick_size[0] + c.joint) + 0.1
        world.add_geom(name="foundation", type=box, rgba=[0.55, 0.55, 0.55, 1],
                       pos=[c.course_start[0], c.course_start[1] - half[0] - 0.05 + length / 2, FOUNDATION_HEIGHT / 2],
                       size=[0.08, length / 2, FOUNDATION_HEIGHT / 2])
        for i in range(c.laid_bricks):
            y = c.course_start[1] + i * (c.brick_size[0] + c.joint)
            world.add_geom(name=f"laid_{i}", type=box, size=[half[1], half[0], half[2]], rgba=[0.7, 0.3, 0.2, 1],
                           pos=[c.course_start[0], y, FOUNDATION_HEIGHT + half[2]])
        brick = world.add_body(name="brick", pos=[*c.pallet_pos, PALLET_HEIGHT + half[2]])
        brick.add_freejoint(name="brick_free")
        brick.add_geom(type=box, size=[half[1], half[0], half[2]], mass=c.brick_mass, rgba=[0.75, 0.32, 0.2, 1],
                       friction=[1.0, 0.005, 0.0001], condim=4)
        slot = world.add_site(name="slot", pos=list(self._slot_position()), size=[half[1], half[0], half[2]],
                              type=box, rgba=[0.2, 0.8, 0.2, 0.25])
        slot.group = 2

    def reset_task(self, rng: np.random.Generator) -> None:
        c = self.config
        xy = np.array(c.pallet_pos) + rng.uniform(-c.pallet_jitter, c.pallet_jitter, 2)
        yaw = rng.uniform(-c.yaw_jitter, c.yaw_jitter)
        adr = self.brick_joint.qposadr[0]
        self.data.qpos[adr:adr + 3] = [*xy, PALLET_HEIGHT + c.brick_size[2] / 2]
        self.data.qpos[adr + 3:adr + 7] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        self.skill_controller.reset(self.arm_qpos())
        self.expert_phase, self.expert_wait = "approach", 0

    def brick_pose(self) -> tuple[np.ndarray, float]:
        return self.data.xpos[self.brick_body].copy(), yaw_of_quaternion(self.data.xquat[self.brick_body])

    def apply_action(self, action: np.ndarray) -> None:
        self.control_step(self.skill_controller.target_pos + action[:3] * self.config.action_scale,
                          self.skill_controller.target_yaw + 0.2 * float(action[3]), gripper_closed=action[4] > 0)

    def observe(self) -> dict[str, np.ndarray]:
        image = self.render_cameras()[self.config.camera.name]
        pos, yaw = self.brick_pose()
        state = np.concatenate([self.tcp_pos(), [self.gripper_opening()], pos, [yaw], self.slot])
        return {"image": image, "state": state}

    def quantities(self) -> dict[str, Any]:
        pos, yaw = self.brick_pose()
        distance = float(np.linalg.norm(pos - self.slot))
        yaw_error = abs(wrap_angle(2 * yaw)) / 2  # a brick is symmetric under a half turn
        released = self.gripper_opening() > 0.8 * self.robot.description.gripper_open
        success = distance < self.config.tolerance and yaw_error < self.config.yaw_tolerance and released
        return {"distance": distance, "yaw_error": yaw_error, "brick_height": float(pos[2]), "success": success}

    # ---- the scripted expert: the same moves as the pick-and-lay composition, as actions -------
    EXPERT_PHASES = ("approach", "descend", "close", "lift", "carry", "lower", "release", "retreat")

    def expert_action(self) -> np.ndarray:
        """ExpertTask: above the brick, down, close, up, over the slot, down, open, up; a phase ends on arrival."""
        c, ctrl = self.config, self.skill_controller
        brick, slot = self.brick_pose()[0], self.slot
        targets = {  # phase -> (TCP target, jaw yaw, gripper closed)
            "approach": (brick + [0, 0, 0.12], self.grasp_yaw("brick"), False),
            "descend": (brick + [0, 0, 0.03], self.grasp_yaw("brick"), False),
            "close": (ctrl.target_pos, ctrl.target_yaw, True),
            "lift": (np.array([*ctrl.target_pos[:2], slot[2] + 0.20]), ctrl.target_yaw, True),
            "carry": (slot + [0, 0, 0.20], self.place_yaw("slot"), True),
            "lower": (slot + [0, 0, 0.035], self.place_yaw("slot"), True),
            "release": (ctrl.target_pos, ctrl.target_yaw, False),
            "retreat": (slot + [0, 0, 0.15], ctrl.target_yaw, False),
        }
        target, yaw, closed = targets[self.expert_phase]
        delta = np.asarray(target, float) - ctrl.target_pos
        turn = wrap_angle(float(yaw) - ctrl.target_yaw)
        if self.expert_phase in ("close", "release"):
            self.expert_wait += 1
            arrived = self.expert_wait > 4  # the fingers need a few control periods to travel
        else:
            arrived = np.linalg.norm(self.tcp_pos() - target) < 0.01 and abs(turn) < 0.05
        if arrived and self.expert_phase != "retreat":
            self.expert_phase = self.EXPERT_PHASES[self.EXPERT_PHASES.index(self.expert_phase) + 1]
            self.expert_wait = 0
        move = np.clip(delta / c.action_scale, -1.0, 1.0)
        return np.array([*move, np.clip(turn / 0.2, -1.0, 1.0), 1.0 if closed else -1.0], np.float32)

    # ---- what skills may refer to: above=brick, at=slot (skillforge.capabilities) ------------
    def locations(self) -> dict[str, Callable[[], np.ndarray]]:
        """``brick``: its centre; ``slot``: the centre of the empty place at the end of the course."""
        return {"brick": lambda: self.brick_pose()[0], "slot": lambda: self.slot}

    def grasp_yaw(self, name: str) -> float | None:
        """Close the jaws across the brick's 65 mm width: the tool's closing axis (its y) along the brick's x."""
        if name != "brick":
            return None
        return wrap_angle(self.brick_pose()[1] + np.pi / 2)

    def place_yaw(self, name: str) -> float | None:
        """The tool yaw that lays a brick grasped by ``grasp_yaw`` along the course."""
        return np.pi / 2 if name == "slot" else None
