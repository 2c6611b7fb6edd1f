"""The reach env: a target sphere in front of the robot, Cartesian actions, an image observation."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np

from skillforge.controller import CartesianController
from skillforge.env import RobotTaskEnv
from skillforge.errors import ConfigError
from skillforge.scene import CameraConfig, SceneBuilder
from skillforge.tasks.reach.config import ReachConfig


class ReachEnv(RobotTaskEnv):
    """Observation: ``image`` (HxWx3 uint8) and ``state`` (arm q, TCP, target); action: dx, dy, dz, dyaw."""

    task_name = "reach"
    provides = ("success", "distance")
    expert_skill = "reach_target"

    def __init__(self, config: ReachConfig, robot, reward=None, reward_name: str = "") -> None:
        low, high = np.asarray(config.target_low), np.asarray(config.target_high)
        if np.any(low > high):
            raise ConfigError(f"task.target_low={list(config.target_low)} must not exceed task.target_high="
                              f"{list(config.target_high)} on any axis (they are the target box's corners)")
        self.target = np.zeros(3)
        super().__init__(config, robot, reward, reward_name)
        self.target_mocap = self.model.body("target").mocapid[0]
        self.controller = CartesianController(robot)
        cam = config.camera
        self.observation_space = gymnasium.spaces.Dict({
            "image": gymnasium.spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8),
            "state": gymnasium.spaces.Box(-np.inf, np.inf, (len(robot.description.arm_joints) + 6,), np.float64),
        })
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (4,), np.float32)

    @property
    def action_names(self) -> tuple[str, ...]:
        return ("dx", "dy", "dz", "dyaw")

    def camera_configs(self) -> list[CameraConfig]:
        return [self.config.camera]

    def build_scene(self, builder: SceneBuilder) -> None:
        super().build_scene(builder)
        builder.add_marker("target", rgba=(0.9, 0.2, 0.1, 0.8), radius=self.config.success_radius)

    def reset_task(self, rng: np.random.Generator) -> None:
        self.target = rng.uniform(self.config.target_low, self.config.target_high)
        self.data.mocap_pos[self.target_mocap] = self.target
        self.controller.reset(self.arm_qpos())

    def apply_action(self, action: np.ndarray) -> None:
        dpos = action[:3] * self.config.action_scale
        q_target = self.controller.command(self.arm_qpos(), dpos, float(action[3]) * self.config.yaw_scale)
        self.set_arm_targets(q_target)
        self.simulate()

    def observe(self) -> dict[str, np.ndarray]:
        image = self.render_cameras()[self.config.camera.name]
        state = np.concatenate([self.arm_qpos(), self.tcp_pos(), self.target])
        return {"image": image, "state": state}

    def quantities(self) -> dict[str, Any]:
        distance = float(np.linalg.norm(self.tcp_pos() - self.target))
        return {"distance": distance, "success": distance < self.config.success_radius}

    # ---- capabilities (skillforge.capabilities) ----------------------------------------------
    def make_skill_controller(self) -> CartesianController:
        """Skills steer the same controller the actions do, so the two never fight over the arm."""
        return self.controller

    def locations(self) -> dict[str, Callable[[], np.ndarray]]:
        """``target``: the sphere's centre."""
        return {"target": lambda: self.target}

    def view_config(self) -> dict[str, Any]:
        return {"camera": dataclasses.asdict(self.config.camera)}

    def expert_action(self) -> np.ndarray:
        """Straight-line servoing of the TCP toward the target, through the same Cartesian controller."""
        delta = (self.target - self.tcp_pos()) / self.config.action_scale
        return np.append(np.clip(delta, -1.0, 1.0), 0.0).astype(np.float32)
