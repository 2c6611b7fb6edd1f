"""The tile env: install a ceiling tile in a suspended grid, from a stand on the lift's deck.

The tile (0.60 m) is wider than the opening between the flanges (0.586 m): it has to be tilted, passed up
through the cell, levelled above the grid and lowered onto the four flanges. The arm holds it from below
with a vacuum cup between the finger pads (``suction``). Success is judged by physics, never by pixels:
the tile rests on the target cell's flanges, level within 2 degrees, centred within 15 mm, and stays so
for a second after the cup let go.

Action (7,): tool motion (dx, dy, dz) and rotation vector (world frame), scaled, and the cup (> 0: on; with
``task.release=at_end`` the cup holds until the last step instead).
Observation (Dict): ``image`` (one view, uint8 SxSx3; the episode's view, see ``evaluation_cases``),
``proprio`` (11: tool position - cell centre, the tool's x and z axes, cup engaged, step fraction),
``held`` (9: the held tile's position and x and z axes in the target cell's frame, what a robot knows from where
its cup took the tile and where it located the cell; for an actor with ``learner.actor.observations=[proprio,held]``)
and ``privileged`` (9: tile position - cell centre, its x and z axes, world frame), for an asymmetric critic.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import gymnasium
import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from skillforge.capabilities import EvalCase, EvalPlan
from skillforge.controller import PoseController
from skillforge.demos.recording import Demonstration
from skillforge.env import RobotTaskEnv
from skillforge.errors import ConfigError, SceneError
from skillforge.fields import check_ranges
from skillforge.render import VISIBLE_GROUPS
from skillforge.reward import ObservationReward, start_reward_episode
from skillforge.scene import ROBOT_PREFIX, CameraConfig, SceneBuilder
from skillforge.tasks.tile.config import TileTaskConfig
from skillforge.tasks.tile.curriculum import StartCurriculum
from skillforge.tasks.tile.expert import near_yaw
from skillforge.tasks.tile.look import Look, view_cameras
from skillforge.tasks.tile.scene import CEILING, TILE, Layout, World, build_world, sample_layout
from skillforge.tasks.tile.start import plan_start, start_under_cell
from skillforge.tasks.tile.start_cache import StartCache

_PROPRIO = 11
_PRIVILEGED = 9
_HELD = 9
POOL_SEED = 1_000_000  # pooled contexts are drawn from seeds POOL_SEED + 0 .. context_pool - 1
ROBOT_GROUP = 2  # the visual group the robot's geoms are drawn in (the robot mask's depth pass draws it alone)
UNDER_CELL_TRIES = 5  # contexts drawn for a task.start=under_cell episode until the expert's carry can be planned


class TileEnv(RobotTaskEnv):
    task_name = "tile"
    provides = ("success", "installed", "released", "still_s", "tile_offset", "tile_tilt_deg", "tile_height_error",
                "tile_above_grid", "held", "progress")
    expert_skill = "install_tile"
    # the motion's scales and frame, the release it ends in and the episode's length (proprio's step fraction)
    acting_keys = ("actions", "release", "seat", "max_steps", "control_dt")

    def __init__(self, config: TileTaskConfig, robot, reward=None, reward_name: str = "") -> None:
        check_config(config)
        self.config: TileTaskConfig = config
        self.layout: Layout | None = None
        self.view = config.views.names[0]
        super().__init__(config, robot, reward, reward_name)
        self.world = World(self.model, config)
        self.look = Look(self.model, config)
        self.controller = PoseController(robot)
        self.suction_eq = self.model.equality("suction").id
        self.hand_body = self.model.body(ROBOT_PREFIX + self._hand_name()).id
        robot_bodies = [b for b in range(self.model.nbody) if self.model.body(b).name.startswith(ROBOT_PREFIX)]
        self._robot_geoms = set(np.flatnonzero(np.isin(self.model.geom_bodyid, robot_bodies)).tolist())
        self._robot_geom_ids = np.array(sorted(self._robot_geoms))
        self._group_robot_geoms()
        self.suction_on = False
        self.released_at: float | None = None
        self.still_s = 0.0
        size = config.views.image_size
        self.observation_space = gymnasium.spaces.Dict({
            "image": gymnasium.spaces.Box(0, 255, (size, size, 3), np.uint8),
            "proprio": gymnasium.spaces.Box(-10.0, 10.0, (_PROPRIO,), np.float32),
            "held": gymnasium.spaces.Box(-10.0, 10.0, (_HELD,), np.float32),
            "privileged": gymnasium.spaces.Box(-10.0, 10.0, (_PRIVILEGED,), np.float32),
            "view": gymnasium.spaces.Box(0.0, 1.0, (len(config.views.names),), np.float32),
            **({"robot_mask": gymnasium.spaces.Box(0, 1, (size, size), np.uint8)} if config.views.robot_mask else {}),
        })
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (7,), np.float32)
        self._expert = None
        self._demonstrator = None
        self._context_frame: dict[str, np.ndarray] | None = None
        self.in_segment = False  # in the learned part of the skill (task.release=at_end applies there only)
        self.seated = False  # task.release=seat: whether the arm found the held tile in reach of its seat
        self._grid_geoms: set[int] | None = None
        self._planned: dict[tuple, tuple[np.ndarray, Any]] = {}  # a pooled context's start posture and expert
        self._start_cache: StartCache | None = None  # pooled starts planned before, on disk (start_cache.py)
        self.curriculum = StartCurriculum(config.start_spread, config.start_curriculum, config.start_pace,
                                          config.start_stage, frontier_share=config.start_frontier)
        self._training_share: float | None = None  # where the running training episode started along the way

    def _hand_name(self) -> str:
        spec = self.robot.load_spec()
        return spec.site(self.robot.description.tool_site).parent.name

    # ---- the scene ---------------------------------------------------------------------------
    @property
    def action_names(self) -> tuple[str, ...]:
        return ("dx", "dy", "dz", "rx", "ry", "rz", "suction")

    @property
    def trace_viewpoint(self) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
        """From below and aside the grid, as the installer stands: above it the slab hides everything."""
        target = self.layout.cell_center(self.config) if self.layout else np.array([0.4, 0.0, 1.1])
        look = (float(target[0]) * 0.5, float(target[1]) * 0.5 - 0.2, float(target[2]) * 0.6)
        return (look[0] + 1.9, look[1] - 1.9, 0.35), look

    def camera_configs(self) -> list[CameraConfig]:
        size = self.config.views.image_size
        return [CameraConfig(name=name, width=size, height=size) for name in self.config.views.names]

    def build_scene(self, builder: SceneBuilder) -> None:
        build_world(builder.spec, self.config)
        builder.attach_robot(self.robot)
        for camera in self.camera_configs():
            builder.add_camera(camera)
        spec = builder.spec
        spec.add_equality(name="suction", type=mujoco.mjtEq.mjEQ_WELD, name1=ROBOT_PREFIX + self._hand_name(),
                          name2=TILE, active=False, objtype=mujoco.mjtObj.mjOBJ_BODY)

    # ---- an episode --------------------------------------------------------------------------
    def reset_task(self, rng: np.random.Generator) -> None:
        options = self.reset_options
        names = self.config.views.names
        chosen = names[int(rng.integers(len(names)))] if self.config.views.episode_view == "random" else names[0]
        self.view = options.get("view", chosen)
        if self.view not in self.config.views.names:
            raise ConfigError(f"view {self.view!r} is not one of task.views.names ({', '.join(self.config.views.names)})")
        under_cell = self.config.start == "under_cell"
        evaluation = bool(options.get("evaluation"))  # a judged episode: no training aid (pool, spread) applies
        if self._training_share is not None:  # the last training episode ended: in the seat or not
            self.curriculum.ended(self._training_share, self.seated)
            self._training_share = None
        self.in_segment, self.seated = False, False
        for attempt in range(UNDER_CELL_TRIES if under_cell else 1):
            if attempt:  # the carry of the last context cannot be planned: another one, from a fresh state
                mujoco.mj_resetData(self.model, self.data)
                self.set_arm_qpos(self.robot.home_qpos)
                self.start_gripper_open()
            pooled = int(rng.integers(self.config.context_pool)) if self.config.context_pool and not evaluation \
                else None
            context_rng = np.random.default_rng(POOL_SEED + pooled) if pooled is not None else rng
            self._set_context(context_rng, options, pooled)
            if not under_cell:
                return
            if self._expert is None:
                self._expert = self._fallback_expert()
            if self._expert.complete:
                break
        self._context_frame = self.observe()  # the context's first frame: the tile still on its cart
        share = 0.0 if evaluation else self.curriculum.draw(rng)  # tasks/tile/curriculum.py
        start_under_cell(self, share)
        self.in_segment = True
        self._training_share = None if evaluation else share

    def resume_state(self) -> dict[str, Any]:
        """What an episode starts from besides the RNG: the start curriculum's state (``Replayable`` keeps it at
        each reset; a resumed run puts it back before replaying the episode)."""
        return {"curriculum": self.curriculum.state(), "training_share": self._training_share,
                "seated": self.seated}

    def restore_resume_state(self, state: dict[str, Any]) -> None:
        if state:
            self.curriculum.restore(state["curriculum"])
            self._training_share, self.seated = state["training_share"], bool(state["seated"])

    def _set_context(self, rng: np.random.Generator, options: dict[str, Any], pooled: int | None = None) -> None:
        """Draw a context from ``rng`` and plan the arm's start in it; a pooled context's plan is made once."""
        self.layout = sample_layout(self.config, rng, options.get("target"))
        self.world.place(self.model, self.data, self.layout, rng)
        view_cameras(self.model, self.config, rng)
        if self.config.context.look:
            self.look.randomize(self.model, rng)
        self._release(at_once=True)
        self.released_at, self.still_s = None, 0.0
        self._expert = None
        self._context_frame = None
        key = (pooled, repr(options.get("target")))
        if pooled is not None and key not in self._planned:  # planned by another worker or an earlier run?
            self._start_cache = self._start_cache or StartCache(self)
            if (stored := self._start_cache.load(*key)) is not None:
                self._planned[key] = stored
        if pooled is not None and key in self._planned:
            q_start, expert = self._planned[key]
            self.set_arm_qpos(q_start)
            self._expert = copy.copy(expert) if expert is not None else None
            if self._expert is not None:
                self._expert.skip_to(0)
        else:
            plan_start(self)
            if pooled is not None and self._expert is None and self.config.start == "under_cell":
                self._expert = self._fallback_expert()  # kept with the plan: a pooled context is not planned twice
            if pooled is not None:
                self._planned[key] = (self.arm_qpos(), copy.copy(self._expert) if self._expert else None)
                self._start_cache.save(*key, *self._planned[key])
        mujoco.mj_forward(self.model, self.data)
        self.simulate(max(1, round(0.2 / self.model.opt.timestep)))  # the tile settles on the rails
        self.controller.reset(self.arm_qpos())

    def _fallback_expert(self):
        """The expert from the posture plan_start fell back to, when no start posture keeps its whole path
        feasible: its path says where it fails (``failed_at``), and the episode draws another context."""
        from skillforge.tasks.tile.expert import TileExpert

        return TileExpert(self)

    def context_observation(self, first_observation: Any) -> Any:
        """The tile on its cart, also when the episode starts under the cell: what the demonstrations start from."""
        if self._context_frame is None:
            self._context_frame = first_observation
        return self._context_frame

    def begin_segment(self) -> None:
        """The learned part of the skill starts now (a pick skill calls this under the cell): the step count and
        ``max_steps`` start again, ``task.release=at_end`` counts from here, and a reward learned from video starts
        its episode here, from the context's first frame."""
        self.step_count = 0
        self.in_segment = True
        self.controller.reset(self.arm_qpos())
        if isinstance(self.reward_fn, ObservationReward):
            observation = self.observe()
            start_reward_episode(self.reward_fn, self.context_observation(observation), self.max_episode_steps,
                                 self.quantities, observation)

    def retreat_direction(self) -> np.ndarray:
        """Retreats: away from a tile just set on the flanges is down."""
        return np.array([0.0, 0.0, -1.0])

    def control_step(self, target_pos: np.ndarray, yaw: float | None = None, gripper_closed: bool | None = None,
                     max_step: float = 0.03) -> None:
        """SkillControl: the tool toward ``target_pos`` keeping its orientation (it points up at the tile);
        ``gripper_closed`` is the cup (True: on). ``yaw`` is ignored."""
        delta = self.skill_delta(self.controller, target_pos, max_step)
        self.set_arm_targets(self.controller.command(self.arm_qpos(), delta, np.zeros(3)))
        if gripper_closed is True and not self.suction_on:
            self._engage()
        elif gripper_closed is False and self.suction_on:
            self._release()
        self.simulate()
        self._track_stillness()

    def pose_collides(self, q: np.ndarray, tile: tuple[np.ndarray, np.ndarray] | None = None) -> str:
        """What the arm at ``q`` (and the tile, if its pose is given: held) would touch besides each other, as
        "geom|geom", or "" for nothing; the state is put back as it was. The expert's planner checks its path with it."""
        saved_qpos = self.data.qpos.copy()
        self.data.qpos[self.arm_qpos_adr] = q
        tile_geom = self.world.tile_geom
        if tile is not None:
            adr = self.world.tile_joint.qposadr[0]
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, np.asarray(tile[1], float).ravel())
            self.data.qpos[adr:adr + 3], self.data.qpos[adr + 3:adr + 7] = tile[0], quat
        mujoco.mj_forward(self.model, self.data)
        hit = ""
        for c in self.data.contact[:self.data.ncon]:
            ours = [g in self._robot_geoms or (tile is not None and g == tile_geom) for g in (c.geom1, c.geom2)]
            robot_and_tile = tile_geom in (c.geom1, c.geom2) and any(g in self._robot_geoms for g in (c.geom1, c.geom2))
            if ours[0] != ours[1] and not robot_and_tile:
                hit = f"{self.model.geom(c.geom1).name}|{self.model.geom(c.geom2).name}"
                break
        self.data.qpos[:] = saved_qpos
        mujoco.mj_forward(self.model, self.data)
        return hit

    def apply_action(self, action: np.ndarray) -> None:
        at_end = self.config.release in ("at_end", "seat") and self.in_segment
        last = at_end and self.step_count + 1 >= self.config.max_steps
        if self.seated:  # task.release=seat seated the tile before the segment's end: the arm waits below it
            self.set_arm_targets(self.controller.command(self.arm_qpos(), np.zeros(3), np.zeros(3)))
            self.simulate()
            self._track_stillness()
            return
        q = self.controller.command(self.arm_qpos(), *self.action_delta(action))
        self.set_arm_targets(q)
        want = self.suction_on if at_end else bool(action[6] > 0.0)  # at_end: the cup keeps what it has
        if want and not self.suction_on:
            self._engage()
        elif not want and self.suction_on:
            self._release()
        self.simulate()
        seating = self.config.release == "seat" and self.in_segment and self.suction_on
        # the contact scan only when seating is possible: it is not free, and other releases never need it
        if seating and (last or self.config.seat.when == "inside" or self._tile_touches_grid()) \
                and self.seat_reachable():
            self._seat()  # the held tile met its seat's region (at the end, or touching the grid)
            self.seated = True
            self._let_go_and_settle()
            return
        if self.suction_on and self._suction_force() > self.config.suction.max_force:
            self._release()  # the cup tore off: the tile falls
        self._track_stillness()
        if last and not (self.config.release == "seat" and self.config.seat.miss == "hold" and self.suction_on):
            self._let_go_and_settle()

    def action_delta(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The world-frame move and rotation vector of an action (``task.actions.frame`` says which axes it uses)."""
        a = self.config.actions
        dpos, drot = action[:3] * a.move_scale, action[3:6] * a.turn_scale
        if a.frame == "tool":  # about and along the commanded tool's own axes
            rot = self.controller.target_rot
            dpos, drot = rot @ dpos, rot @ drot
        return dpos, drot

    def _tile_touches_grid(self) -> bool:
        """The tile is in contact with the ceiling's grid (its T-bars; not the installed tiles)."""
        if self._grid_geoms is None:
            m, root = self.model, self.model.body(CEILING).id
            self._grid_geoms = {g for g in range(m.ngeom) if m.body_rootid[m.geom_bodyid[g]] == root
                                and g not in self.world.installed.values()}
        tile = self.world.tile_geom
        return any((c.geom1 == tile and c.geom2 in self._grid_geoms) or (c.geom2 == tile and c.geom1 in self._grid_geoms)
                   for c in self.data.contact[:self.data.ncon])

    def seat_reachable(self) -> bool:
        """The held tile is inside ``task.seat``'s region: through the opening, above its cell, level, nearly square."""
        cfg, seat = self.config, self.config.seat
        cell = self.layout.cell_center(cfg)
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        tilt = math.degrees(math.acos(float(np.clip(tile_rot[2, 2], -1.0, 1.0))))
        yaw = math.atan2(tile_rot[1, 0], tile_rot[0, 0])
        off_square = math.degrees(abs(yaw - near_yaw(self.layout.grid_yaw, yaw)))  # a square tile: every 90 deg
        underside = float(tile_pos[2] - cfg.tile.thickness / 2 - cell[2])  # above the flanges' top
        return (self.suction_on and float(np.linalg.norm(tile_pos[:2] - cell[:2])) < seat.max_offset
                and tilt < seat.max_tilt_deg and off_square < seat.max_yaw_deg
                and -0.005 < underside < cfg.grid.web_height + seat.max_height)

    def _seat(self) -> None:
        """``task.release=seat``, for a tile inside the seat region (``seat_reachable``): lifted clear of the webs,
        centred over its cell and squared there, then lowered onto the flanges by the arm (the tool keeps its grip
        on the tile, so its target follows the tile's). The fit between the webs is +-2 mm and 0.4 degrees, so the
        tile is squared above them, never while it passes them."""
        cfg = self.config
        cell = self.layout.cell_center(cfg)
        self.controller.reset(self.arm_qpos())  # a policy pushing the tile into the grid wound its target up
        held_pos, held_rot = self._held_tile_pose()
        tool_rot = self.data.site_xmat[self.tcp_site_id].reshape(3, 3)
        in_tile = held_rot.T @ (self.tcp_pos() - held_pos), held_rot.T @ tool_rot  # the tool in the held tile's frame
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        self._drive_tool(tile_pos + tile_rot @ in_tile[0], tile_rot @ in_tile[1])  # hold it where the grid pushed it
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        yaw = near_yaw(self.layout.grid_yaw, math.atan2(tile_rot[1, 0], tile_rot[0, 0]))
        square = Rotation.from_euler("z", yaw).as_matrix()
        clear = cell[2] + cfg.grid.web_height + 0.01  # 1 cm over the webs' top
        lift_z = tile_pos[2] + max(0.0, clear - self._lowest_corner(tile_pos, tile_rot))
        over_z = max(lift_z, clear + cfg.tile.thickness / 2)
        rest_z = cell[2] + cfg.tile.thickness / 2 + 0.001
        for center, turn in (([tile_pos[0], tile_pos[1], lift_z], tile_rot), ([cell[0], cell[1], over_z], square)):
            self._drive_tool(np.asarray(center) + turn @ in_tile[0], turn @ in_tile[1])
        for z in (over_z, rest_z + 0.02, rest_z):  # by the tile's measured pose: the arm lags its target
            self._align_tile(np.array([cell[0], cell[1], z]), square)

    def _held_tile_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the cup holds the tile: the weld's pose from the hand, not where contacts may have pushed it."""
        eq = self.model.eq_data[self.suction_eq]
        hand_pos, hand_rot = self.data.xpos[self.hand_body], self.data.xmat[self.hand_body].reshape(3, 3)
        rel_rot = np.empty(9)
        mujoco.mju_quat2Mat(rel_rot, eq[6:10])
        return hand_pos + hand_rot @ eq[3:6], hand_rot @ rel_rot.reshape(3, 3)

    def _lowest_corner(self, pos: np.ndarray, rot: np.ndarray) -> float:
        """The height of the lowest of the tile's corners at ``pos``/``rot`` (world z)."""
        half = np.array([self.config.tile.size, self.config.tile.size, self.config.tile.thickness]) / 2
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        return float(np.min((signs * half) @ rot.T[:, 2]) + pos[2])

    def _align_tile(self, center: np.ndarray, rot: np.ndarray, tries: int = 4) -> None:
        """Move the held tile to ``center``/``rot`` by its measured pose, not the tool's target: the arm lags its
        target (more so after the tile pushed on the grid), and the webs leave a fraction of a degree."""
        ctrl = self.controller
        for _ in range(tries):
            tile_pos, tile_rot = self.world.tile_pose(self.data)
            turn = Rotation.from_matrix(rot @ tile_rot.T)
            shift = center - tile_pos
            if np.linalg.norm(shift) < 5e-4 and turn.magnitude() < 1e-3:
                return
            tcp = self.tcp_pos()
            moved = tile_pos + shift + turn.apply(tcp - tile_pos)  # the tool turned about the tile's centre, shifted
            self._drive_tool(ctrl.target_pos + (moved - tcp), turn.as_matrix() @ ctrl.target_rot)

    def _drive_tool(self, pos: np.ndarray, rot: np.ndarray, periods: int = 40) -> None:
        """Move the controller's target to the tool pose ``pos``/``rot`` at half the action's speed, then let the
        arm catch up for a few periods."""
        a, ctrl = self.config.actions, self.controller
        for _ in range(periods):
            dpos = pos - ctrl.target_pos
            drot = Rotation.from_matrix(rot @ ctrl.target_rot.T).as_rotvec()
            if np.linalg.norm(dpos) < 5e-4 and np.linalg.norm(drot) < 2e-3:
                break
            dpos *= min(1.0, 0.5 * a.move_scale / max(np.linalg.norm(dpos), 1e-12))
            drot *= min(1.0, 0.5 * a.turn_scale / max(np.linalg.norm(drot), 1e-12))
            self.set_arm_targets(ctrl.command(self.arm_qpos(), dpos, drot))
            self.simulate()
        for _ in range(20):  # until the arm is there, not only its target
            if np.linalg.norm(self.tcp_pos() - pos) < 5e-4:
                break
            self.set_arm_targets(ctrl.command(self.arm_qpos(), np.zeros(3), np.zeros(3)))
            self.simulate()

    def _let_go_and_settle(self) -> None:
        """The end of a fixed-length segment: the cup lets go, the arm backs off downward (as the expert's retreat
        does) while the tile settles for the success time (up to three times it, for a tile still moving), and the
        step is judged after that."""
        self._release()
        still_time = self.config.success.still_time
        periods = int(np.ceil(still_time / self.control_dt + 1e-9)) + 2
        for k in range(3 * periods):
            if k >= periods and (self.still_s >= still_time + 1e-9 or not self._installed()[0]):
                break
            self.set_arm_targets(self.controller.command(self.arm_qpos(), np.array([0.0, 0.0, -0.01]), np.zeros(3)))
            self.simulate()
            self._track_stillness()

    # ---- the vacuum cup ------------------------------------------------------------------------
    def _engage(self) -> bool:
        """Weld the tile to the hand where it is now, if the pads touch its underside."""
        if not self._cup_touches_tile():
            return False
        hand_pos, hand_rot = self.data.xpos[self.hand_body], self.data.xmat[self.hand_body].reshape(3, 3)
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        rel_pos = hand_rot.T @ (tile_pos - hand_pos)
        rel_quat = np.empty(4)
        mujoco.mju_mat2Quat(rel_quat, (hand_rot.T @ tile_rot).ravel())
        eq = self.model.eq_data[self.suction_eq]
        eq[0:3] = 0.0  # the weld point: the tile's centre
        eq[3:6], eq[6:10] = rel_pos, rel_quat
        eq[10] = 1.0  # torque scale
        self.data.eq_active[self.suction_eq] = 1
        self.model.body_gravcomp[self.world.tile_body] = 1.0  # the controller knows its payload, as a cobot's does
        self.suction_on = True
        self.released_at = None
        return True

    def _release(self, at_once: bool = False) -> None:
        was_on = self.suction_on
        self.data.eq_active[self.suction_eq] = 0
        self.model.body_gravcomp[self.world.tile_body] = 0.0
        self.suction_on = False
        if was_on and not at_once:
            self.released_at = float(self.data.time)
            self.still_s = 0.0

    def _cup_touches_tile(self) -> bool:
        tcp = self.tcp_pos()
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        local = tile_rot.T @ (tcp - tile_pos)  # the TCP in the tile's frame
        pad_tips = local[2] + self.robot.description.tool.pad_reach  # the pads reach past the TCP along its z
        underside = -self.config.tile.thickness / 2
        half = self.config.tile.size / 2 - 0.05
        facing = float(self.data.site_xmat[self.tcp_site_id].reshape(3, 3)[:, 2] @ tile_rot[:, 2]) > 0.9
        return facing and abs(local[0]) < half and abs(local[1]) < half and \
            abs(pad_tips - underside) < self.config.suction.reach

    def _suction_force(self) -> float:
        d = self.data
        rows = np.flatnonzero((d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == self.suction_eq))
        return float(np.linalg.norm(d.efc_force[rows[:3]])) if len(rows) else 0.0

    # ---- what happened -----------------------------------------------------------------------
    def _track_stillness(self) -> None:
        if self.released_at is None or self.suction_on:
            self.still_s = 0.0
            return
        installed, _ = self._installed()
        speed = float(np.linalg.norm(self.data.qvel[self.world.tile_joint.dofadr[0]:][:3]))
        self.still_s = self.still_s + self.control_dt if installed and speed < self.config.success.still_speed else 0.0

    def _installed(self) -> tuple[bool, dict[str, float]]:
        cfg, s = self.config, self.config.success
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        cell = self.layout.cell_center(cfg)
        tilt = math.degrees(math.acos(float(np.clip(tile_rot[2, 2], -1.0, 1.0))))
        offset = float(np.linalg.norm(tile_pos[:2] - cell[:2]))
        height_error = float(tile_pos[2] - cfg.tile.thickness / 2 - cell[2])
        ok = tilt < s.max_tilt_deg and offset < s.max_offset and abs(height_error) < s.max_height_error
        return ok, {"tile_tilt_deg": tilt, "tile_offset": offset, "tile_height_error": height_error}

    def quantities(self) -> dict[str, Any]:
        installed, measures = self._installed()
        tile_pos, _ = self.world.tile_pose(self.data)
        above = bool(tile_pos[2] - self.config.tile.thickness / 2 > self.layout.cell_center(self.config)[2])
        released = self.released_at is not None and not self.suction_on
        success = installed and released and self.still_s >= self.config.success.still_time - 1e-9
        return {"success": bool(success), "installed": bool(installed), "released": bool(released),
                "still_s": self.still_s, "held": bool(self.suction_on), "tile_above_grid": above,
                "progress": self._progress(measures, above), "seated": bool(self.seated), **measures}

    def _progress(self, measures: dict[str, float], above: bool) -> float:
        """A dense oracle in [0, 1] for comparison rewards: nearness to resting level and centred on the flanges."""
        near = math.exp(-measures["tile_offset"] / 0.1) * math.exp(-abs(measures["tile_height_error"]) / 0.1)
        level = math.exp(-measures["tile_tilt_deg"] / 10.0)
        return float(0.5 * near + 0.3 * near * level + 0.2 * float(above))

    # ---- observations ------------------------------------------------------------------------
    def observe(self) -> dict[str, np.ndarray]:
        size = self.config.views.image_size
        image, robot_mask = np.zeros((size, size, 3), np.uint8), np.zeros((size, size), np.uint8)
        if self.config.views.render:  # the episode's view only: the others would double the cost of a step
            if self.config.views.robot_mask:
                image, shown = self.renderer.render_with_group(self.data, self.view, ROBOT_GROUP)
                robot_mask = shown.astype(np.uint8)
            else:
                image = self.renderer.render(self.data, self.view)
            self.last_images = {self.view: image}
        cell = self.layout.cell_center(self.config) if self.layout else np.zeros(3)
        tool_rot = self.data.site_xmat[self.tcp_site_id].reshape(3, 3)
        tile_pos, tile_rot = self.world.tile_pose(self.data)
        proprio = np.concatenate([self.tcp_pos() - cell, tool_rot[:, 0], tool_rot[:, 2],
                                  [float(self.suction_on), self.step_count / self.config.max_steps]])
        privileged = np.concatenate([tile_pos - cell, tile_rot[:, 0], tile_rot[:, 2]])
        to_cell = self._cell_rotation().T  # world -> the cell's frame (x along the grid's runners, z up)
        held = np.concatenate([to_cell @ (tile_pos - cell), to_cell @ tile_rot[:, 0], to_cell @ tile_rot[:, 2]])
        view = (np.asarray(self.config.views.names) == self.view).astype(np.float32)  # the camera the reward sees
        observation = {"image": image, "proprio": np.clip(proprio, -10, 10).astype(np.float32), "view": view,
                       "held": np.clip(held, -10, 10).astype(np.float32),
                       "privileged": np.clip(privileged, -10, 10).astype(np.float32)}
        if self.config.views.robot_mask:
            observation["robot_mask"] = robot_mask
        return observation

    def _group_robot_geoms(self) -> None:
        """Draw the robot's visible geoms in a group of their own, so that the robot mask is one depth pass of
        them (``CameraRenderer.render_with_group``). The group is drawn by default, so every view is unchanged."""
        groups = self.model.geom_group
        visible = self._robot_geom_ids[groups[self._robot_geom_ids] < VISIBLE_GROUPS]
        others = np.setdiff1d(np.arange(self.model.ngeom), self._robot_geom_ids)
        if np.any(groups[others] == ROBOT_GROUP):
            raise SceneError(f"the tile scene draws geoms that are not the robot's in group {ROBOT_GROUP}, which "
                             "the robot mask keeps for the robot; put them in another group")
        groups[visible] = ROBOT_GROUP

    def _cell_rotation(self) -> np.ndarray:
        """The target cell's frame in the world: the grid's yaw about z."""
        yaw = self.layout.grid_yaw if self.layout else 0.0
        return Rotation.from_euler("z", yaw).as_matrix()

    # ---- capabilities (skillforge.capabilities) ----------------------------------------------
    @property
    def scripted_expert(self):
        """The episode's scripted expert (``tasks/tile/expert.py``), planned on first use."""
        from skillforge.tasks.tile.expert import TileExpert

        if self._expert is None:
            self._expert = TileExpert(self)
        return self._expert

    def expert_action(self) -> np.ndarray:
        """ExpertTask: pick from below, tilt, thread up through the cell, level, turn back, lower, let go."""
        return self.scripted_expert.action()

    def demonstrate(self, frames: int, viewing_size: int, rng: np.random.Generator) -> Demonstration:
        """Demonstrates: a person's hands install the tile while the robot stands by (tasks/tile/demonstrator.py)."""
        from skillforge.tasks.tile.demonstrator import TileDemonstrator

        if self._demonstrator is None or self._demonstrator.viewing_size != viewing_size:
            self._demonstrator = TileDemonstrator(self, viewing_size)
        return self._demonstrator.demonstrate(frames, rng)

    def evaluation_cases(self) -> EvalPlan:
        """One case per view: the policy sees the episode through that camera."""
        cases = tuple(EvalCase(name=view, group=view, options={"view": view}) for view in self.config.views.names)
        return EvalPlan(cases=cases, case_kind="view", group_kind="camera", description="views")

    def locations(self) -> dict[str, Callable[[], np.ndarray]]:
        """``tile``: the tile's centre; ``cell``: the target cell's centre on the flanges' plane; ``stand``."""
        return {"tile": lambda: self.world.tile_pose(self.data)[0],
                "cell": lambda: self.layout.cell_center(self.config),
                "stand": lambda: np.array([*self.config.stand.center, self.config.stand.height])}

    def view_config(self) -> dict[str, Any]:
        v = self.config.views
        return {"views.names": list(v.names), "views.image_size": v.image_size, "views.jitter": v.jitter,
                "views.aim_jitter": v.aim_jitter,
                "context.look": self.config.context.look}


def check_config(config: TileTaskConfig) -> None:
    """Reject configs the env cannot honour, naming the key (the fields' ranges too, for a config built in code)."""
    problems = check_ranges(config, "task")
    if config.tile.size <= config.grid.pitch - config.grid.flange_width:
        problems.append(f"task.tile.size={config.tile.size} must exceed the opening between the flanges "
                        f"({config.grid.pitch - config.grid.flange_width:.3f} m), or the tile would fall through")
    if config.tile.size >= config.grid.pitch - config.grid.web_thickness:
        problems.append(f"task.tile.size={config.tile.size} must fit between the webs "
                        f"({config.grid.pitch - config.grid.web_thickness:.3f} m)")
    if not config.views.names or len(set(config.views.names)) != len(config.views.names):
        problems.append("task.views.names must name each view once")
    unknown = [v for v in config.views.names if v not in ("iso", "bottom", "side")]
    if unknown:
        problems.append(f"task.views.names has {', '.join(unknown)}; the views are iso, bottom and side")
    if min(config.grid.cells) < 3:
        problems.append(f"task.grid.cells={list(config.grid.cells)} must be at least 3 x 3 (an inner target cell)")
    if problems:
        raise ConfigError("; ".join(problems))
