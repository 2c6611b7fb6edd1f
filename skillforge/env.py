"""The base of every task env: a compiled scene with the robot in it, as a gymnasium env.

A task subclasses :class:`RobotTaskEnv`, builds its world in ``build_scene``, and implements
``reset_task``, ``apply_action``, ``observe`` and ``quantities``. The base owns what every task
shares: the robot's joint addressing in the scene, its controller, cameras, stepping and reward,
and the skill-control surface (``skillforge.capabilities.SkillControl``).

The order of calls, which a subclass relies on:

- ``__init__``: the subclass sets what its scene needs, then calls ``super().__init__``, which calls
  ``world_file()``, ``build_scene(builder)`` and ``camera_configs()`` and compiles the model; after it
  returns, ``self.model`` and ``self.data`` exist and the subclass sets its spaces.
- ``reset``: MuJoCo's reset, the robot at home with the gripper open, ``reset_task(rng)`` (the reset's
  ``options``, e.g. an evaluation case's, are in ``self.reset_options``; ``{"evaluation": True}`` marks a judged
  episode, to which no ``training_only`` setting applies), then ``observe()``; a reward
  that reads observations then starts its episode from ``context_observation``.
- ``step``: ``apply_action(action)`` (already clipped to the action space), then ``quantities()``
  exactly once (kept as ``last_quantities`` for anyone who wants them again), then ``observe()``, then
  the reward from both (a reward learned from video reads the observation; ``skillforge.reward``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import gymnasium
import mujoco
import numpy as np

from skillforge.errors import ActionError
from skillforge.fields import valid
from skillforge.geometry import wrap_angle
from skillforge.render import CameraRenderer
from skillforge.reward import ObservationReward, Reward, check_reward_fits, start_reward_episode
from skillforge.robot import Robot
from skillforge.scene import ROBOT_PREFIX, CameraConfig, PhysicsConfig, SceneBuilder

if TYPE_CHECKING:
    from skillforge.controller import CartesianController

GRIPPER_TICK_STEPS = 5  # physics steps between moves of a travelling gripper command (10 ms at 2 ms steps)


@dataclass(kw_only=True)
class TaskConfig:
    """Fields every task config has; tasks subclass it."""

    max_steps: int = field(default=50, metadata=valid("steps before an episode is truncated", at_least=1))
    control_dt: float = field(default=0.05, metadata=valid("seconds of simulation per env step", above=0))
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)


class RobotTaskEnv(gymnasium.Env):
    """A robot task in MuJoCo. Subclasses fill in the task; this class does the plumbing."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"]}
    task_name = "task"
    provides: tuple[str, ...] = ("success",)  # quantities a reward may read
    # config keys (a section stands for its keys) that define what a trained policy's actions and observations mean:
    # the policy skill refuses a task where they differ from the policy's training run's
    acting_keys: ClassVar[tuple[str, ...]] = ()

    def __init__(self, config: TaskConfig, robot: Robot, reward: Reward | None, reward_name: str = "") -> None:
        self.config = config
        self.robot = robot
        if reward is not None:
            check_reward_fits(reward_name, reward, self.task_name, self.provides)
        self.reward_fn = reward
        builder = SceneBuilder(self.world_file(), physics=config.physics)
        self.build_scene(builder)
        self.model = builder.compile()
        self.data = mujoco.MjData(self.model)
        self.cameras = tuple(self.camera_configs())
        self.renderer = CameraRenderer(self.model, {c.name: (c.height, c.width) for c in self.cameras})
        self._index_robot()
        self.substeps = max(1, round(config.control_dt / self.model.opt.timestep))
        self.traced_bodies = self._traced_bodies()
        self.step_count = 0
        self.faults: dict[str, int] = {}  # episodes ended by a fault, by reason (non-finite action, diverged physics)
        self._warnings_at_reset = 0
        self._last_observation: Any = None
        self.last_images: dict[str, np.ndarray] = {}  # what observe() rendered last; tracers reuse it
        self.last_quantities: dict[str, Any] = {}  # what quantities() returned at the last step or control period
        self.reset_options: dict[str, Any] = {}  # the options of the last reset (an evaluation case's, say)
        self._skill_controller: CartesianController | None = None
        self._state_names: tuple[str, ...] | None = None

    # ---- what a task provides -------------------------------------------------------------
    def world_file(self):  # -> Path | None
        """The task's MJCF world, or None to start from an empty spec."""
        return

    def build_scene(self, builder: SceneBuilder) -> None:
        builder.add_ground_and_light()
        builder.attach_robot(self.robot)
        for camera in self.camera_configs():
            builder.add_camera(camera)

    def camera_configs(self) -> list[CameraConfig]:
        return [CameraConfig()]

    def reset_task(self, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def apply_action(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def observe(self) -> Any:
        raise NotImplementedError

    def quantities(self) -> dict[str, Any]:
        """Named task quantities after a step; must include ``success``. Called once per step."""
        raise NotImplementedError

    def locations(self) -> dict[str, Callable[[], np.ndarray]]:
        """The names skills may refer to (``move_to(above=NAME)``, ``place(at=NAME)``), each with a function giving
        its world point now. A skill puts the TCP ``height`` above that point, so at ``height=0`` the TCP is at
        the point and the finger pads reach ``robot.description.tool.pad_reach`` below it. None by default."""
        return {}

    def default_reward(self, quantities: dict[str, Any]) -> float:
        return float(quantities["success"])

    def reward(self, quantities: dict[str, Any], observation: Any = None) -> float:
        """The run's reward plugin over ``quantities`` (an :class:`ObservationReward` over the ``observation``
        after the step too), or the task's default reward without one."""
        if isinstance(self.reward_fn, ObservationReward):
            if observation is None:
                raise ValueError(f"the reward of task '{self.task_name}' reads observations: pass the step's observation")
            return float(self.reward_fn.score(quantities, observation, self.step_count))
        return float(self.reward_fn(quantities)) if self.reward_fn else self.default_reward(quantities)

    def context_observation(self, first_observation: Any) -> Any:
        """The observation an :class:`ObservationReward` starts each episode from: the context's first frame. The
        reset's own by default; a task whose reset already moves the robot on (an IK approach before the learned
        part) returns the one it kept from before that."""
        return first_observation

    # ---- robot plumbing ---------------------------------------------------------------------
    def _index_robot(self) -> None:
        desc = self.robot.description
        joint = lambda n: self.model.joint(ROBOT_PREFIX + n)
        self.arm_qpos_adr = np.array([joint(n).qposadr[0] for n in desc.arm_joints])
        self.arm_qvel_adr = np.array([joint(n).dofadr[0] for n in desc.arm_joints])
        self.arm_ctrl_ids = np.array([self.model.actuator(ROBOT_PREFIX + n).id for n in desc.arm_actuators])
        self.gripper_ctrl_ids = np.array(
            [self.model.actuator(ROBOT_PREFIX + n).id for n in desc.gripper_actuators], dtype=int)
        self.finger_qpos_adr = np.array([joint(n).qposadr[0] for n in desc.finger_joints], dtype=int)
        self.gripper_goal = desc.gripper_open
        self.tcp_site_id = self.model.site(ROBOT_PREFIX + desc.tool_site).id

    def _traced_bodies(self) -> tuple[str, ...]:
        names = [self.model.body(i).name for i in range(1, self.model.nbody)]
        return tuple(n for n in names if n)

    @property
    def control_dt(self) -> float:
        """Seconds of simulation per env step (and per skill control period)."""
        return float(self.config.control_dt)

    @property
    def max_episode_steps(self) -> int:
        return int(self.config.max_steps)

    @property
    def action_names(self) -> tuple[str, ...]:
        """A name per action entry, for plots (a task with its own action space names them)."""
        return tuple(f"a{i}" for i in range(int(np.prod(self.action_space.shape))))

    @property
    def trace_viewpoint(self) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
        """Where a recording's 3D view looks from and at, ``(eye, target)`` in world coordinates; None: the tracer
        frames the robot and the objects from in front, aside and above (a task under a ceiling says otherwise)."""
        return None

    @property
    def robot_state_names(self) -> tuple[str, ...]:
        """The entries of :meth:`robot_state`: each arm joint, the tool's position, the gripper's opening."""
        if self._state_names is None:
            joints = tuple(f"joints/{name}" for name in self.robot.description.arm_joints)
            self._state_names = (*joints, "tcp/x", "tcp/y", "tcp/z", "gripper")
        return self._state_names

    def robot_state(self) -> np.ndarray:
        """What a trace plots of the robot each step: joint positions (rad), TCP position (m), gripper opening."""
        return np.concatenate([self.data.qpos[self.arm_qpos_adr], self.data.site_xpos[self.tcp_site_id],
                               [self.gripper_opening()]])

    def arm_qpos(self) -> np.ndarray:
        return self.data.qpos[self.arm_qpos_adr].copy()

    def tcp_pos(self) -> np.ndarray:
        return self.data.site_xpos[self.tcp_site_id].copy()

    def set_arm_qpos(self, q: np.ndarray) -> None:
        """Teleport the arm (resets only) and hold it there."""
        self.data.qpos[self.arm_qpos_adr] = q
        self.data.qvel[self.arm_qvel_adr] = 0.0
        self.data.ctrl[self.arm_ctrl_ids] = q

    def set_arm_targets(self, q: np.ndarray) -> None:
        self.data.ctrl[self.arm_ctrl_ids] = q

    def set_gripper(self, closed: bool, *, at_once: bool = False) -> None:
        """Send the gripper open or closed. With the robot's ``gripper_speed`` the command then travels there
        while :meth:`simulate` runs, as a real gripper's does: a command that jumps lets the finger servos slam
        the pads in at their force limit (1.6 m/s on the iiwa's), 3 mm per physics step, so they sink into a thin
        part and the contact pushes them up on top of it. ``at_once`` jumps anyway (resets)."""
        desc = self.robot.description
        self.gripper_goal = desc.gripper_closed if closed else desc.gripper_open
        if at_once or desc.gripper_speed <= 0:
            self.data.ctrl[self.gripper_ctrl_ids] = self.gripper_goal

    def start_gripper_open(self) -> None:
        """Fingers and command both fully open now (resets): open, not opening."""
        self.data.qpos[self.finger_qpos_adr] = self.robot.description.gripper_open
        self.set_gripper(closed=False, at_once=True)

    def gripper_travel_time(self) -> float:
        """Seconds until the gripper command reaches where :meth:`set_gripper` sent it."""
        speed = self.robot.description.gripper_speed
        if speed <= 0 or not len(self.gripper_ctrl_ids):
            return 0.0
        return abs(self.gripper_goal - float(self.data.ctrl[self.gripper_ctrl_ids[0]])) / speed

    def simulate(self, steps: int | None = None) -> None:
        steps = steps or self.substeps
        speed, ids = self.robot.description.gripper_speed, self.gripper_ctrl_ids
        while steps > 0 and speed > 0 and len(ids) and self.data.ctrl[ids[0]] != self.gripper_goal:
            chunk = min(steps, GRIPPER_TICK_STEPS)
            current = float(self.data.ctrl[ids[0]])
            reach = speed * chunk * self.model.opt.timestep
            gap = self.gripper_goal - current  # the last tick lands on the goal exactly, so the loop ends
            self.data.ctrl[ids] = self.gripper_goal if abs(gap) <= reach else current + np.sign(gap) * reach
            mujoco.mj_step(self.model, self.data, nstep=chunk)
            steps -= chunk
        if steps > 0:
            mujoco.mj_step(self.model, self.data, nstep=steps)

    def render_cameras(self) -> dict[str, np.ndarray]:
        self.last_images = self.renderer.render_all(self.data)
        return self.last_images

    # ---- gymnasium ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        self.set_arm_qpos(self.robot.home_qpos)
        self.start_gripper_open()
        self._skill_controller = None
        self.last_quantities = {}
        self.reset_options = dict(options or {})
        self.reset_task(self.np_random)
        mujoco.mj_forward(self.model, self.data)
        self.step_count = 0
        observation = self.episode_started(self.observe())
        if isinstance(self.reward_fn, ObservationReward):
            start_reward_episode(self.reward_fn, self.context_observation(observation), self.max_episode_steps,
                                 self.quantities, observation)
        return observation, {}

    def step(self, action):
        action = np.asarray(action, dtype=float)
        if action.shape != self.action_space.shape:
            raise ActionError(f"action has shape {action.shape}; task '{self.task_name}' expects {self.action_space.shape}")
        if not np.all(np.isfinite(action)):  # a diverged policy: this episode fails, the training goes on
            return self._end_on_fault("non-finite action")
        self.apply_action(np.clip(action, self.action_space.low, self.action_space.high))
        self.step_count += 1
        if self._physics_diverged():
            return self._end_on_fault("physics diverged")
        quantities = self.last_quantities = self.quantities()
        observation = self._last_observation = self.observe()  # before the reward: a reward may read it
        reward = self.reward(quantities, observation)
        terminated = bool(quantities["success"])
        truncated = self.step_count >= self.config.max_steps and not terminated
        info = {"success": bool(quantities["success"]), "quantities": quantities, "fault": ""}
        return observation, float(reward), terminated, truncated, info

    def episode_started(self, observation: Any) -> Any:
        """What a reset must call with its first observation (a task that overrides ``reset`` too): MuJoCo's
        warnings so far are the reset's, and a step that faults returns this observation."""
        self._warnings_at_reset = self._instability_warnings()
        self._last_observation = observation
        return observation

    def _instability_warnings(self) -> int:
        """MuJoCo's count of bad accelerations, velocities and positions (it resets an unstable state itself)."""
        w = mujoco.mjtWarning
        return int(sum(self.data.warning[k].number for k in (w.mjWARN_BADQACC, w.mjWARN_BADQVEL, w.mjWARN_BADQPOS)))

    def _physics_diverged(self) -> bool:
        """MuJoCo warned (bad accelerations, a reset of the state) or the state is no longer finite."""
        warned = self._instability_warnings() > self._warnings_at_reset
        return warned or not (np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel)))

    def _end_on_fault(self, reason: str):
        """End the episode as a failure, named in ``info["fault"]`` (learners count it), with the last observation
        that was valid: nothing is simulated or rewarded."""
        self.faults[reason] = self.faults.get(reason, 0) + 1
        info = {"success": False, "quantities": dict(self.last_quantities), "fault": reason}
        return self._last_observation, 0.0, True, False, info

    # ---- skill-level control: what composed skills drive, beside the task's own action space ----
    @property
    def skill_controller(self) -> CartesianController:
        """The Cartesian controller skills steer (made by ``make_skill_controller`` after each reset)."""
        if self._skill_controller is None:
            self._skill_controller = self.make_skill_controller()
            self._skill_controller.reset(self.arm_qpos())
        return self._skill_controller

    def make_skill_controller(self) -> CartesianController:
        """A controller without workspace bounds; a task whose actions steer a controller may return that one."""
        return self.robot.controller()

    def control_step(self, target_pos: np.ndarray, yaw: float | None = None, gripper_closed: bool | None = None,
                     max_step: float = 0.03) -> None:
        """One control period toward a world-frame TCP target (at most ``max_step`` metres of target motion)."""
        controller = self.skill_controller
        delta = self.skill_delta(controller, target_pos, max_step)
        dyaw = 0.0 if yaw is None else float(np.clip(wrap_angle(yaw - controller.target_yaw), -0.3, 0.3))
        self.set_arm_targets(controller.command(self.arm_qpos(), delta, dyaw))
        if gripper_closed is not None:
            self.set_gripper(gripper_closed)
        self.simulate()

    def skill_delta(self, controller: Any, target_pos: np.ndarray, max_step: float) -> np.ndarray:
        """The move of ``controller``'s target toward ``target_pos`` for one control period (at most ``max_step``
        metres), after putting the target back on the TCP if something else moved the arm."""
        if np.linalg.norm(controller.target_pos - self.tcp_pos()) > 0.05:
            controller.reset(self.arm_qpos())
        delta = np.asarray(target_pos, dtype=float) - controller.target_pos
        distance = float(np.linalg.norm(delta))
        return delta * (max_step / distance) if distance > max_step else delta

    def gripper_opening(self) -> float:
        """Mean finger joint position: the gripper's current opening in actuator units."""
        return float(np.mean(self.data.qpos[self.finger_qpos_adr])) if len(self.finger_qpos_adr) else 0.0

    def gripper_empty(self) -> bool:
        """The jaws have closed on nothing (the fingers are at their closed stop)."""
        return self.robot.description.gripper_empty(self.gripper_opening())

    def gripper_holding(self) -> bool:
        """Something holds the fingers apart: neither at their closed stop nor fully open."""
        return self.robot.description.gripper_holding(self.gripper_opening())

    def locate(self, name: str) -> np.ndarray:
        """World position of a name of :meth:`locations`; anything else is a one-line error listing them."""
        where = self.locations().get(name)
        if where is None:
            from skillforge.errors import SkillError

            raise SkillError(f"task '{self.task_name}' has nothing called '{name}' to locate; "
                             f"known: {', '.join(self.locatable()) or 'none (the task declares no locations)'}")
        return np.asarray(where(), dtype=float).copy()

    def locatable(self) -> list[str]:
        """Names ``locate`` understands, for error messages and docs."""
        return list(self.locations())

    def render(self):
        return self.renderer.render(self.data, self.cameras[0].name)

    def close(self) -> None:
        self.renderer.close()
