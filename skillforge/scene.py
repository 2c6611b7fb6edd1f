"""Assembling simulation scenes with ``mujoco.MjSpec``: a task's world plus an attached robot.

The robot lives in its own file (Pinocchio reads only the first body tree of an MJCF) and is
attached here under a prefix, so scene names never clash with robot names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from skillforge.errors import SceneError
from skillforge.fields import valid
from skillforge.robot import Robot

ROBOT_PREFIX = "robot/"


@dataclass(kw_only=True)
class PhysicsConfig:
    """Solver settings that hold a grasp honestly: elliptic cones, impratio 10 (docs/DESIGN.md, "Choices")."""

    timestep: float = field(default=0.002, metadata=valid("physics step (s)", above=0))
    impratio: float = field(default=10.0, metadata=valid("friction-to-normal impedance ratio", above=0))
    noslip_iterations: int = field(default=0, metadata=valid("extra no-slip solver passes (cuts grasp slip)",
                                                             at_least=0))


@dataclass(kw_only=True)
class CameraConfig:
    """A fixed camera looking at ``lookat`` from ``pos``; learning cameras are small and shadowless."""

    name: str = field(default="overview", metadata={"help": "camera name in the scene and the trace"})
    pos: tuple[float, float, float] = field(default=(1.5, -1.1, 1.1), metadata={"help": "camera position (m)"})
    lookat: tuple[float, float, float] = field(default=(0.35, 0.0, 0.4), metadata={"help": "point it looks at (m)"})
    fovy: float = field(default=50.0, metadata=valid("vertical field of view (deg)", above=0, at_most=179))
    width: int = field(default=48, metadata=valid("image width (px)", at_least=1))
    height: int = field(default=48, metadata=valid("image height (px)", at_least=1))


def look_at_xyaxes(pos: np.ndarray, lookat: np.ndarray) -> np.ndarray:
    """MuJoCo camera ``xyaxes`` for a camera at ``pos`` looking at ``lookat`` with world z up."""
    forward = np.asarray(lookat, float) - np.asarray(pos, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:  # looking straight down: pick world x as right
        right = np.array([1.0, 0.0, 0.0]) if forward[2] < 0 else np.array([-1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return np.concatenate([right, up])


class SceneBuilder:
    """Builds one scene: a world (empty or from the task's MJCF), the robot, cameras, then compiles."""

    def __init__(self, world_file: Path | None = None, physics: PhysicsConfig | None = None) -> None:
        if world_file is not None and not Path(world_file).is_file():
            raise SceneError(f"scene file {world_file} not found; check the task plugin's assets")
        try:
            self.spec = mujoco.MjSpec.from_file(str(world_file)) if world_file else mujoco.MjSpec()
        except Exception as exc:
            raise SceneError(f"scene file {world_file} does not load: {str(exc).splitlines()[0]}") from exc
        self._configure(physics or PhysicsConfig())
        self.robot: Robot | None = None

    def _configure(self, physics: PhysicsConfig) -> None:
        option = self.spec.option
        option.timestep = physics.timestep
        option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        option.solver = mujoco.mjtSolver.mjSOL_NEWTON
        option.impratio = physics.impratio
        option.noslip_iterations = physics.noslip_iterations
        quality = self.spec.visual.quality
        quality.shadowsize = 0  # the default shadow map makes software rendering ~30x slower
        quality.offsamples = 0

    def add_ground_and_light(self) -> None:
        """A checker-free ground plane and one light: enough for a task without its own world file."""
        world = self.spec.worldbody
        world.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[6, 6, 0.1],
                       rgba=[0.75, 0.75, 0.72, 1])
        world.add_light(name="sun", pos=[0.5, 0.0, 3.0], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                        castshadow=0)

    def attach_robot(self, robot: Robot) -> None:
        """Attach the robot's own spec at its base position, under the ``robot/`` prefix."""
        frame = self.spec.worldbody.add_frame(pos=list(robot.base_pos))
        try:
            self.spec.attach(robot.load_spec(), prefix=ROBOT_PREFIX, frame=frame)
        except Exception as exc:
            raise SceneError(f"robot '{robot.name}' cannot be attached: {str(exc).splitlines()[0]}") from exc
        self.robot = robot

    def add_camera(self, camera: CameraConfig) -> None:
        self.spec.worldbody.add_camera(
            name=camera.name, pos=list(camera.pos),
            xyaxes=list(look_at_xyaxes(np.array(camera.pos), np.array(camera.lookat))), fovy=camera.fovy,
        )

    def add_marker(self, name: str, rgba: tuple[float, float, float, float], radius: float = 0.02) -> None:
        """A mocap sphere that never collides: a target a task can move every episode."""
        body = self.spec.worldbody.add_body(name=name, mocap=True)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], rgba=list(rgba),
                      contype=0, conaffinity=0)

    def compile(self) -> mujoco.MjModel:
        try:
            return self.spec.compile()
        except Exception as exc:
            raise SceneError(f"scene does not compile: {str(exc).splitlines()[0]}") from exc
