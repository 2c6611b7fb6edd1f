"""The grasp env: a MuJoCo KukaDiverseObjectEnv. Move over the tray, descend, close, lift; success is a held lift.

Each step moves the TCP by (dx, dy, dyaw) and descends a fixed amount; at the bottom (or at the last
step) the gripper closes, lifts and holds inside that step, and the episode ends. With
``auto_descend=false`` the action is (dx, dy, dz, dyaw, close) and closing starts the same phase.

Observation (gymnasium Dict):
    image       uint8 (S, S, 3 * cameras): the tray cameras, stacked along the channels
    wrist_image with ``camera_wrist``: uint8 (S, S, 3) from the hand, looking down the approach axis
    first_image with ``first_frame``: ``image`` as it was at reset, before the arm hid part of the tray
    proprio     float32 (7,): TCP position - tray origin (3), sin yaw, cos yaw, gripper opening (0 closed,
                1 open), fraction of the episode's steps used
    privileged  float32 (max_objects * 7,): per object (targets, then distractors, zero-padded) its
                position - tray origin (3) and quaternion wxyz (4), for an asymmetric critic
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import gymnasium
import mujoco
import numpy as np

from skillforge.capabilities import EvalCase, EvalPlan
from skillforge.env import RobotTaskEnv
from skillforge.errors import ConfigError, SkillError
from skillforge.fields import check_ranges
from skillforge.geometry import top_down_rotation, yaw_of
from skillforge.scene import ROBOT_PREFIX, CameraConfig, SceneBuilder
from skillforge.tasks.grasp.cameras import WRIST_CAMERA, SceneLook, TrayRenderer, add_wrist_camera, camera_rigs
from skillforge.tasks.grasp.config import GraspConfig
from skillforge.tasks.grasp.grasping import GraspOutcome, close_and_lift, settle
from skillforge.tasks.grasp.pool import ObjectPool, ObjectSource
from skillforge.tasks.grasp.scene import ObjectSlots, TrayGeometry, add_bin, add_object_slot, add_table_and_tray

_REACH = 10.0  # m: observation bounds; a position beyond (an object flung away) is clipped to them
_PROPRIO_LOW = np.array([-_REACH] * 3 + [-1.0, -1.0, -0.1, 0.0], np.float32)
_PROPRIO_HIGH = np.array([_REACH] * 3 + [1.0, 1.0, 1.1, 1.0], np.float32)


BOTTOM_TOLERANCE_M = 1e-6  # the descent's target within this of the grasp height counts as at the bottom


class GraspEnv(RobotTaskEnv):
    """Top-down grasping of objects dropped in a tray; see the module docstring for spaces."""

    task_name = "grasp"
    provides = ("success", "attempted", "grasped", "lift_height", "object_height", "distance", "slip", "in_bin")
    expert_skill = "top_down_grasp"
    acting_keys = ("actions", "max_steps", "control_dt")  # the motion's scales and where the descent closes

    def __init__(self, config: GraspConfig, robot, reward=None, reward_name: str = "",
                 source: ObjectSource | None = None) -> None:
        check_config(config)
        self.tray = TrayGeometry(center=tuple(config.tray.center), inner_size=tuple(config.tray.size))
        self.rigs = camera_rigs(count=config.cameras.count, lookat=self.tray.origin, azimuth=config.cameras.azimuth,
                                elevation=config.cameras.elevation, distance=config.cameras.distance,
                                fovy=config.cameras.fovy, size=config.cameras.image_size)
        self.camera_names = [rig.name for rig in self.rigs] + ([WRIST_CAMERA] if config.cameras.wrist else [])
        self.source = source or ObjectSource.from_config(config)
        self.pool = ObjectPool.empty()
        self.target_slots: list[int] = []
        self.distractor_slots: list[int] = []
        self.outcome: GraspOutcome | None = None
        self._renderer: TrayRenderer | None = None
        self._rest_z = np.zeros(0)
        super().__init__(config, robot, reward, reward_name)
        self.config: GraspConfig = config
        hx, hy = config.tray.size[0] / 2 - 0.02, config.tray.size[1] / 2 - 0.02
        cx, cy = config.tray.center
        self.grasp_z = self.tray.floor_z + config.actions.grasp_height
        self.controller = robot.controller(bounds=((cx - hx, cy - hy, self.grasp_z),
                                                   (cx + hx, cy + hy, self.tray.floor_z + config.start.height)))
        size, n_act = config.cameras.image_size, 3 if config.actions.auto_descend else 5
        image_space = gymnasium.spaces.Box(0, 255, (size, size, 3 * config.cameras.count), np.uint8)
        self.observation_space = gymnasium.spaces.Dict({
            "image": image_space,
            **({"wrist_image": gymnasium.spaces.Box(0, 255, (size, size, 3), np.uint8)} if config.cameras.wrist
               else {}),
            **({"first_image": image_space} if config.cameras.first_frame else {}),
            "proprio": gymnasium.spaces.Box(_PROPRIO_LOW, _PROPRIO_HIGH, dtype=np.float32),
            "privileged": gymnasium.spaces.Box(-_REACH, _REACH, (config.max_objects * 7,), np.float32),
        })
        self._first_image: np.ndarray | None = None
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        self._install(self.model)

    # ---- scene -------------------------------------------------------------------------------
    @property
    def action_names(self) -> tuple[str, ...]:
        return ("dx", "dy", "dyaw") if self.config.actions.auto_descend else ("dx", "dy", "dz", "dyaw", "close")

    def camera_configs(self) -> list[CameraConfig]:
        return list(self.rigs)

    def build_scene(self, builder: SceneBuilder) -> None:
        quality = builder.spec.visual.quality  # coarser primitives: 48 px frames look the same, render 3x faster
        quality.numslices, quality.numstacks, quality.numquads = 12, 6, 1
        add_table_and_tray(builder.spec, self.tray)
        if self.config.tray.bin:
            add_bin(builder.spec, self.tray, tuple(self.config.tray.bin_pos))
        builder.attach_robot(self.robot)
        for rig in self.rigs:
            builder.add_camera(rig)
        if self.config.cameras.wrist:
            add_wrist_camera(builder.spec, ROBOT_PREFIX + self.robot.description.tool_site,
                             self.config.cameras.wrist_back, self.config.cameras.wrist_fovy)
        for slot, obj in enumerate(self.pool.objects):
            add_object_slot(builder.spec, slot, obj, self.tray)

    def resume_state(self) -> dict[str, Any]:
        """What an episode starts from besides the RNG: the compiled object pool, by name, and how often it served
        (``Replayable`` keeps it at each reset; a resumed run rebuilds it before replaying the episode)."""
        pool = self.pool
        if not pool.objects:
            return {}
        return {"targets": [o.name for o in pool.objects[:pool.n_targets]],
                "distractors": [o.name for o in pool.objects[pool.n_targets:]],
                "named": list(pool.named) if pool.named else None, "episodes": pool.episodes}

    def restore_resume_state(self, state: dict[str, Any]) -> None:
        if not state:
            return
        targets = [self.source.targets.get(n) for n in state["targets"]]
        distractors = [self.source.distractors.get(n) for n in state["distractors"]]
        named = tuple(state["named"]) if state["named"] else None
        self._compile_pool(ObjectPool([*targets, *distractors], len(targets), named, int(state["episodes"])))

    def _compile_pool(self, pool: ObjectPool) -> None:
        self.pool = pool
        builder = SceneBuilder(None, physics=self.config.physics)
        self.build_scene(builder)
        self._install(builder.compile())

    def _install(self, model: mujoco.MjModel) -> None:
        """Adopt a freshly compiled model: data, indices, slots, cameras."""
        self.model, self.data = model, mujoco.MjData(model)
        self._index_robot()
        self.slots = ObjectSlots(model, self.pool.objects, self.tray)
        self.traced_bodies = self._traced_bodies()
        fingers = [model.joint(f"robot/{n}").id for n in self.robot.description.finger_joints]
        self.finger_bodies = model.jnt_bodyid[fingers].copy()
        scene_geoms = [model.geom(n).id for n in ("table", "tray_floor", "tray_wall_px", "tray_wall_nx",
                                                  "tray_wall_py", "tray_wall_ny")]
        recolour = np.concatenate([np.array(scene_geoms, dtype=int), *self.slots.geom_ids])
        self.look = SceneLook(model, self.rigs, self.config.cameras.jitter, recolour)
        if self._renderer is not None:
            self._renderer.bind(model)

    # ---- episodes ------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        gymnasium.Env.reset(self, seed=seed)
        rng = self.np_random
        options = self.reset_options = dict(options or {})
        self.last_quantities = {}
        pool = self.pool.next_for(self.source, self.config, rng, options, fresh=seed is not None)
        if pool is not self.pool:
            self._compile_pool(pool)
        self.target_slots, self.distractor_slots = self.pool.draw(rng, self.config, options)
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        for slot in range(len(self.slots)):
            self.slots.park(model, data, slot)
        self._start_arm(rng)
        self._drop_objects(rng)
        if self.config.cameras.randomize:
            self.look.randomize(model, rng)
        mujoco.mj_forward(model, data)
        settle(self, self.active_slots)
        self.controller.reset(self.arm_qpos())
        self._skill_controller = None  # skills leave the tray (to a bin): theirs is made unbounded
        self._rest_z = np.array([data.xipos[self.slots.body_ids[s], 2] for s in self.target_slots])
        self.step_count, self.outcome = 0, None
        self._first_image = None  # the next observation is the episode's first
        return self.episode_started(self.observe()), {"objects": [self.slots.objects[s].name for s in self.active_slots]}

    @property
    def active_slots(self) -> list[int]:
        return [*self.target_slots, *self.distractor_slots]

    def _start_arm(self, rng: np.random.Generator) -> None:
        """Teleport the arm top-down above a random point of the tray, the jaw within ``start_yaw_range`` of yaw 0, open."""
        cfg = self.config
        xy = self.tray.origin[:2] + rng.uniform(-cfg.start.spread, cfg.start.spread, 2)
        target = np.array([xy[0], xy[1], self.tray.floor_z + cfg.start.height])
        yaw = float(rng.uniform(-cfg.start.yaw_range, cfg.start.yaw_range))
        result = self.robot.ik.solve(self.robot.home_qpos, target - self.robot.base_pos, top_down_rotation(yaw))
        self.set_arm_qpos(result.q_arm)
        self.start_gripper_open()

    def _drop_objects(self, rng: np.random.Generator) -> None:
        """Random yaw and place in the tray; an object that would overlap one already placed goes on top of it."""
        half = np.asarray(self.config.tray.size) / 2
        placed: list[tuple[np.ndarray, float, float]] = []  # (xy, radius, top z)
        for slot in self.active_slots:
            obj = self.slots.objects[slot]
            radius, half_height = obj.bounding_radius, obj.half_height
            reach = np.maximum(half - radius, 0.0)
            for _ in range(10):
                xy = self.tray.origin[:2] + rng.uniform(-reach, reach)
                below = [top for (pxy, pr, top) in placed if np.linalg.norm(xy - pxy) < radius + pr]
                if not below:
                    break
            base = max(below, default=self.tray.floor_z)
            z = base + half_height + 0.004
            yaw = rng.uniform(0.0, 2 * np.pi)
            self.slots.activate(self.model, slot)
            self.slots.place(self.data, slot, np.array([xy[0], xy[1], z]),
                             np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]))
            placed.append((xy, radius, z + half_height))

    # ---- actions ----------------------------------------------------------------------------
    def apply_action(self, action: np.ndarray) -> None:
        cfg = self.config
        if cfg.actions.auto_descend:
            dx, dy, dyaw = action
            dz, close = -cfg.actions.descend_step, False
        else:
            dx, dy, dz_unit, dyaw, close_cmd = action
            dz, close = dz_unit * cfg.actions.move_scale, bool(close_cmd > 0.0)
        dpos = np.array([dx * cfg.actions.move_scale, dy * cfg.actions.move_scale, dz])
        self.set_arm_targets(self.controller.command(self.arm_qpos(), dpos, float(dyaw) * cfg.actions.yaw_scale))
        self.simulate()
        last_step = self.step_count + 1 >= cfg.max_steps
        if close or last_step or (cfg.actions.auto_descend and self._height_above_bottom() <= 0.0):
            self.outcome = close_and_lift(self)

    def _object_left_tray(self) -> bool:
        """An object of this episode is off the tray: beyond its walls (3 cm of slack) or under the table top."""
        tray = self.tray
        half = np.asarray(tray.inner_size) / 2 + tray.wall_thickness + 0.03
        for slot in self.active_slots:
            p = self.data.xipos[self.slots.body_ids[slot]]
            if np.any(np.abs(p[:2] - np.asarray(tray.center)) > half) or p[2] < tray.table_top - 0.05:
                return True
        return False

    def steps_until_close(self) -> int | None:
        """How many steps, this one included, until the jaw closes on its own (the descent reaching the bottom,
        or the last step); None without the automatic descent, where the policy decides."""
        cfg = self.config
        if not cfg.actions.auto_descend:
            return None
        descents = math.ceil(self._height_above_bottom() / cfg.actions.descend_step)
        return max(1, min(descents, cfg.max_steps - self.step_count))

    def _height_above_bottom(self) -> float:
        """How far the descent's target is above the grasp height; at most 0 once the jaw must close."""
        return float(self.controller.target_pos[2] - self.grasp_z - BOTTOM_TOLERANCE_M)

    def step(self, action):
        """The base step, except that an episode ends (terminated) with its one grasp attempt."""
        obs, reward, faulted, _, info = super().step(action)
        if not info["fault"] and self.outcome is None and self._object_left_tray():
            self.faults[OUT_OF_TRAY] = self.faults.get(OUT_OF_TRAY, 0) + 1  # a failure, counted; training goes on
            info = {**info, "success": False, "fault": OUT_OF_TRAY}
            faulted = True
        terminated = self.outcome is not None or faulted
        truncated = self.step_count >= self.config.max_steps and not terminated
        return obs, reward, terminated, truncated, info

    def expert_action(self) -> np.ndarray:
        """The scripted top-down expert (see ``expert.py``)."""
        from skillforge.tasks.grasp.expert import expert_action

        return expert_action(self)

    # ---- observations ------------------------------------------------------------------------
    def observe(self) -> dict[str, np.ndarray]:
        cfg = self.config
        wrist = {}
        if cfg.cameras.render:
            frames = self._render_image()
            self.last_images = {name: frames[:, :, 3 * k:3 * k + 3] for k, name in enumerate(self.camera_names)}
            image = frames[:, :, :3 * len(self.rigs)]
            if cfg.cameras.wrist:
                wrist = {"wrist_image": frames[:, :, 3 * len(self.rigs):].copy()}
        else:
            image = np.zeros(self.observation_space["image"].shape, np.uint8)
            if cfg.cameras.wrist:
                wrist = {"wrist_image": np.zeros(self.observation_space["wrist_image"].shape, np.uint8)}
        tcp = self.tcp_pos() - self.tray.origin
        yaw = yaw_of(self.data.site_xmat[self.tcp_site_id].reshape(3, 3))
        opening = float(np.mean(self.data.qpos[self.finger_qpos_adr])) / self.robot.description.gripper_open
        proprio = np.array([*tcp, np.sin(yaw), np.cos(yaw), opening, self.step_count / cfg.max_steps], np.float32)
        privileged = np.zeros((cfg.max_objects, 7), np.float32)
        for row, slot in enumerate(self.active_slots):
            pose = self.slots.pose(self.data, slot)
            privileged[row, :3] = pose[:3] - self.tray.origin
            privileged[row, 3:] = pose[3:]
        first = {}
        if cfg.cameras.first_frame:
            if self._first_image is None:
                self._first_image = image.copy()
            first = {"first_image": self._first_image.copy()}  # a copy: a consumer may write into it
        return {"image": image, **wrist, **first, "proprio": np.clip(proprio, _PROPRIO_LOW, _PROPRIO_HIGH),
                "privileged": np.clip(privileged.ravel(), -_REACH, _REACH)}

    def _render_image(self) -> np.ndarray:
        """Every camera the env observes, stacked along the channels: the tray rigs, then the wrist."""
        if self._renderer is None:
            self._renderer = TrayRenderer(self.config.cameras.image_size, self.camera_names)
            self._renderer.bind(self.model)
        return self._renderer.render(self.data)

    def quantities(self) -> dict[str, Any]:
        outcome = self.outcome
        coms = np.array([self.data.xipos[self.slots.body_ids[s]] for s in self.target_slots])
        heights = coms[:, 2] - self.tray.table_top
        return {
            "success": bool(outcome and outcome.success),
            "attempted": outcome is not None,
            "grasped": bool(outcome and outcome.grasped),
            "lift_height": float(max(0.0, np.max(coms[:, 2] - self._rest_z))),
            "object_height": float(np.max(heights)),
            "distance": float(np.min(np.linalg.norm(coms - self.tcp_pos(), axis=1))),
            "slip": float(outcome.slip) if outcome else 0.0,
            "lifted_object": outcome.lifted if outcome else "",
            "in_bin": self._objects_in_bin(coms),
        }

    def _objects_in_bin(self, coms: np.ndarray) -> int:
        """Target objects whose centre of mass is inside the bin (0 without ``task.tray.bin``)."""
        if not self.config.tray.bin:
            return 0
        centre = np.array([*self.config.tray.bin_pos, self.tray.table_top])
        rel = coms - centre
        return int(np.sum((np.abs(rel[:, 0]) < 0.12) & (np.abs(rel[:, 1]) < 0.12) & (rel[:, 2] < 0.12)))

    # ---- capabilities (skillforge.capabilities) ----------------------------------------------
    def evaluation_cases(self) -> EvalPlan:
        """One case per object of the configured set, alone in the tray (plus ``distractors``), by category."""
        catalog = self.source.targets
        options = {"distractors": self.config.objects.distractors}
        cases = tuple(EvalCase(name=name, group=catalog.get(name).category, options={"objects": [name], **options})
                      for name in catalog.names())
        return EvalPlan(cases=cases, case_kind="object", group_kind="category",
                        description=f"objects `{self.config.objects.set}`")

    def view_config(self) -> dict[str, Any]:
        """Every key of the ``cameras`` group (image size, poses, the wrist view, randomization), dotted."""
        cameras = self.config.cameras
        return {f"cameras.{f.name}": getattr(cameras, f.name) for f in dataclasses.fields(cameras) if f.name != "render"}

    def locations(self) -> dict[str, Callable[[], np.ndarray]]:
        """``nearest``: the expert's grasp point on the nearest target object, at grasp height; ``tray`` (its floor
        centre), ``bin`` (with ``task.tray.bin=true``: 12 cm above its floor) and each object in the tray by name (its
        centre of mass)."""
        places: dict[str, Callable[[], np.ndarray]] = {"nearest": self._nearest_grasp_point,
                                                       "tray": lambda: self.tray.origin}
        if self.config.tray.bin:
            places["bin"] = lambda: self.data.xpos[self.model.body("bin").id] + np.array([0.0, 0.0, 0.12])
        for slot in self.active_slots:
            places[self.slots.objects[slot].name] = lambda slot=slot: self.data.xipos[self.slots.body_ids[slot]]
        return places

    def _nearest_grasp_point(self) -> np.ndarray:
        from skillforge.tasks.grasp.expert import choose_grasp

        pose = choose_grasp(self)
        if pose is None:
            raise SkillError("no target object in the tray to locate as 'nearest'")
        return np.array([pose.xy[0], pose.xy[1], self.grasp_z])

    def grasp_yaw(self, name: str) -> float | None:
        """The jaw yaw the expert would grasp ``nearest`` with, turned the short way from the current yaw."""
        if name != "nearest":
            return None
        from skillforge.tasks.grasp.expert import choose_grasp, turn_needed

        pose = choose_grasp(self)
        if pose is None:
            return None
        current = self.skill_controller.target_yaw
        return float(current + turn_needed(pose.yaw, current))

    def place_yaw(self, name: str) -> float | None:
        """Objects go into the bin at whatever yaw they were lifted with."""
        return None

    def render(self):
        return self._render_image()[:, :, :3]

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


OUT_OF_TRAY = "object left the tray"
TRAY_HOLDS = 20  # objects: a 0.4 m tray of 5-15 cm tools, one layer


def check_config(config: GraspConfig) -> None:
    """Reject configs the env cannot honour, naming the key (the fields' ranges too, for a config built in code)."""
    problems = check_ranges(config, "task")
    if config.objects.count + config.objects.distractors > TRAY_HOLDS:
        problems.append(f"task.objects.count + task.objects.distractors = "
                        f"{config.objects.count + config.objects.distractors}, but the tray holds at most {TRAY_HOLDS} "
                        "objects dropped side by side (more pile up and take minutes to settle)")
    if config.cameras.wrist and not (0.0 < config.cameras.wrist_fovy < 180.0 and config.cameras.wrist_back > 0.0):
        problems.append(f"task.cameras.wrist_fovy={config.cameras.wrist_fovy} must be in (0, 180) and "
                        f"task.cameras.wrist_back={config.cameras.wrist_back} > 0")
    if not 0.0 < config.actions.grasp_height < config.start.height:
        problems.append(f"task.actions.grasp_height={config.actions.grasp_height} must be in (0, task.start.height)")
    if config.lift.end_height <= config.lift.success_height:
        problems.append(f"task.lift.end_height={config.lift.end_height} must exceed task.lift.success_height")
    if problems:
        raise ConfigError("; ".join(problems))
