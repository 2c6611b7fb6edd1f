"""The scripted IK expert: how a tile goes into a suspended ceiling, as a path of tool poses.

Under the tile on the stand, up to its underside (the cup 15 cm off its centre), the cup on, a lift and out
through the stand's open side; then, in joint space, to under the target cell, the tile's edges turned 45
degrees to the grid and tilted 30 degrees about one of them, so that the line where the tile's plane crosses
the flanges' plane runs along the cell's diagonal (0.83 m of opening for the tile's 0.60 m); slid up along its
own plane, which keeps that line fixed, until its low edge is clear of the webs; levelled by a turn about that
edge, turned square to the grid, centred over the cell, lowered onto the flanges; the cup off, the arm down.

The path is planned once per episode and checked the way it will run: every pose through the controller's own
IK, warm-started, with room in every joint, and against contact (the arm with the scene, the held tile with
everything). Cartesian where the tile's way matters, joint space for the carry, whose end posture is searched
over IK seeds and the iiwa's exact twins (shoulder, elbow and wrist flips) until the rest stays feasible. The
actions are the env's own (pose deltas, scaled and clipped), so what the expert does a policy can do.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from skillforge.geometry import wrap_angle as wrap

if TYPE_CHECKING:
    from skillforge.tasks.tile.config import TileTaskConfig
    from skillforge.tasks.tile.env import TileEnv
    from skillforge.tasks.tile.scene import Layout

THREAD_YAW = np.pi / 4  # the tile's edges along the cell's diagonals while it crosses the flanges' plane
THREAD_TILT = np.radians(30.0)
THREAD_PHI = 0.9  # rad: the tile slides up toward the robot, turned this much off the line of reach (a scan of
# 0 to 1 found 0.75 to 1 best): the rise and the travel then keep room in the iiwa's joints, its fifth above all
WEB_MARGIN = 0.03  # how far past the webs' top the tile's low edge goes before levelling (m)
THREAD_SHIFT = 0.05  # the crossing line sits this far on the tile's low side of the diagonal: the strip of tile
# between the flanges' plane and the webs' top (0.1 m wide at a 20 degree tilt) then stays over the opening
GRIP = 0.15  # the cup holds the tile this far from its centre, on the tool's -y side: the tile's low side while it
# is threaded, which passes the cell last, so the hand stays under the opening when the tile's centre has slid up
# past it over the neighbouring cell
CLEAR_PHASES = ("aside", "carry", "thread", "level", "square", "over_cell", "lower")  # the held tile touches nothing
PRE_THREAD_DROPS = (0.12, 0.05)  # the carry ends this far below the threading's start, clear of the grid (m)
CARRY_JOINT_STEP = 0.05  # rad per step at most on the carry
ASIDE = (0.40, 0.30, 0.20)  # how far the tile is slid out through the stand's open side, first that works (m)
MAX_POSTURES = 24  # carry ends tried per drop, nearest first
LIMIT_MARGIN = 0.10  # rad: a planned posture keeps every joint this far inside its range (execution lags)


def thread_axis_yaw(cell_xy: np.ndarray) -> float:
    """The direction (rad) of the tilt axis for a cell centred at ``cell_xy``: across the tile's way up, which
    leads toward the robot's base turned by THREAD_PHI. The grid is hung with a diagonal along it."""
    inward = float(np.arctan2(-cell_xy[1], -cell_xy[0]))
    way = inward + THREAD_PHI  # the horizontal direction the tile slides in
    return way - np.pi / 2  # the tool's x, with the tool's y (the tile's up-slope) along the way


def tool_rotation(yaw: float, tilt: float = 0.0) -> np.ndarray:
    """The tool pointing up (its z the tile's normal), turned by ``yaw`` about world z and tilted by ``tilt``
    about its own x: a tile held flat on the pads has exactly this orientation."""
    return Rotation.from_euler("z", yaw).as_matrix() @ Rotation.from_euler("x", tilt).as_matrix()


def near_yaw(yaw: float, preferred: float) -> float:
    """``yaw`` turned by the quarter turn nearest ``preferred``: a square tile looks the same every 90 degrees."""
    quarter = np.pi / 2
    return float(yaw + quarter * np.round((preferred - yaw) / quarter))


def twins(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[np.ndarray]:
    """``q`` and the postures that put the iiwa's tool in exactly the same pose: its shoulder, elbow and wrist
    are each three axes through one point, so (a + pi, -b, c + pi) on any such triple changes nothing but the
    links' way round. Only those inside the joint ranges."""
    out = []
    for flips in itertools.product((False, True), repeat=3):
        twin = np.array(q, dtype=float)
        for flip, (a, b, c) in zip(flips, ((0, 1, 2), (2, 3, 4), (4, 5, 6))):
            if flip:
                twin[b] = -twin[b]
                for j in (a, c):
                    twin[j] += np.pi if twin[j] + np.pi <= upper[j] else -np.pi
        if np.all(twin >= lower) and np.all(twin <= upper):
            out.append(twin)
    return out


def install_poses(cfg: TileTaskConfig, layout: Layout, thread_yaw: float, tilt: float = THREAD_TILT,
                  shift: float = THREAD_SHIFT, web_margin: float = WEB_MARGIN) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The tile's own way in, as (phase, centre, rotation) from under the cell to resting on its flanges: tilted by
    ``tilt`` about ``thread_yaw`` (a cell diagonal), slid up along its plane (which keeps the line where it crosses
    the flanges' plane fixed, ``shift`` to its low side of the cell centre) until its low edge is ``web_margin``
    past the webs, levelled by a turn about that edge, turned square, centred and lowered. Any hand that holds
    the tile, the robot's or the demonstrator's, follows these."""
    cell = layout.cell_center(cfg)
    tilted = tool_rotation(thread_yaw, tilt)
    v, half = tilted[:, 1], cfg.tile.size / 2  # the tilted tile's in-plane up direction
    v_flat = np.array([v[0], v[1], 0.0]) / np.linalg.norm(v[:2])
    line = cell - shift * v_flat  # where it crosses the flanges' plane
    below = line - (half + 0.03) * v  # its top edge 3 cm under the flanges' plane
    above = line + (half + (cfg.grid.web_height + web_margin) / np.sin(tilt)) * v  # its low edge past the webs
    low_edge = above - half * v
    levelled = low_edge + half * v_flat  # turned about the low edge: the tile flat just above the webs
    square = tool_rotation(near_yaw(layout.grid_yaw, thread_yaw))
    over = np.array([cell[0], cell[1], levelled[2]])
    rest = np.array([cell[0], cell[1], cell[2] + cfg.tile.thickness / 2 + 0.001])
    turns = [(f"level{k}", low_edge + half * (np.cos(t) * v_flat + np.sin(t) * np.array([0, 0, 1.0])),
              tool_rotation(thread_yaw, t)) for k, t in enumerate(np.linspace(tilt, 0, 6)[1:])]
    return [("thread_start", below, tilted), ("thread", above, tilted), *turns, ("square", levelled, square),
            ("over_cell", over, square), ("lower", rest + [0, 0, 0.02], square), ("seat", rest, square)]


@dataclass(frozen=True)
class Waypoint:
    pos: np.ndarray
    rot: np.ndarray
    suction: bool
    phase: str
    hold: int = 0  # steps to stay once there
    slow: bool = False
    q: np.ndarray | None = None  # the arm's posture there, as planning solved it (None past a failure)


class TileExpert:
    """Follows a planned waypoint path with the env's own actions; one per episode, made on the first call."""

    def __init__(self, env: TileEnv, planned: tuple[list[Waypoint], bool, str] | None = None) -> None:
        """Plans the path from the arm's posture now, or follows ``planned`` (path, complete, failed_at): a path
        planned before in the same context (tasks/tile/start_cache.py)."""
        self.env = env
        cfg = env.config
        self.offset = env.robot.description.tool.pad_reach + cfg.tile.thickness / 2  # TCP -> tile's mid-plane
        self.cell = env.layout.cell_center(cfg)
        self.start = env.layout.tile_start.copy()
        self.failed_at = ""  # where planning found the path leaving the arm's reach, if it did
        self.complete = False  # the whole path stays inside the joint ranges
        if planned is None:
            self.path = self._plan()
        else:
            self.path, self.complete, self.failed_at = planned
        self.index, self.waited = 0, 0
        self.arrival = (2e-3, 1e-2)  # (m, rad): a waypoint is reached when the controller's target is this near it

    # ---- planning -----------------------------------------------------------------------------
    def tool_for_tile(self, center: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool pose holding a tile with this centre and orientation (the cup GRIP off centre, on the tool's -y)."""
        return center - self.offset * rot[:, 2] - GRIP * rot[:, 1], rot

    def _plan(self) -> list[Waypoint]:
        """The whole path from the arm's posture now; ``complete`` says whether all of it stays inside the joint
        ranges and touches nothing. Each pose is checked through IK warm-started as the controller will solve it."""
        env = self.env
        q = env.arm_qpos()
        pos, rot = env.controller.tool_pose(q)
        start_yaw = float(Rotation.from_matrix(rot).as_euler("zyx")[0])  # the env put the tool square to the tile
        # the tilt axis along the cell's diagonal nearest the ideal one (the grid hangs within a few degrees of it)
        thread_yaw = near_yaw(env.layout.grid_yaw + np.pi / 4, thread_axis_yaw(self.cell[:2]))
        pick, q_aside = self._cartesian(pos, rot, q, self._pick(tool_rotation(start_yaw)))
        if q_aside is None:
            return pick
        open_side = np.array([-np.sin(env.config.stand.yaw), np.cos(env.config.stand.yaw), 0.0])  # the stand's +y
        for distance in ASIDE:  # out through the open side, as far as the arm goes (the carry is checked anyway)
            tile_at = pick[-1].pos + self.offset * pick[-1].rot[:, 2] + GRIP * pick[-1].rot[:, 1] + distance * open_side
            out, q_out = self._cartesian(pick[-1].pos, pick[-1].rot, q_aside,
                                         [("aside", tile_at, pick[-1].rot, True, 0, False)])
            if q_out is not None:
                pick, q_aside = pick + out, q_out
                break
        grip = float(np.pi / 2 * np.round(wrap(start_yaw - thread_yaw) / (np.pi / 2)))  # the tool's quarter turn
        # against the tile's frame in the threading: chosen at the start (the env tries each), kept to the end
        turn = Rotation.from_euler("z", grip).as_matrix()
        place = [(name, center, rot @ turn, *rest) for name, center, rot, *rest in self._place(thread_yaw)]
        failures, partial = [], pick
        for drop in PRE_THREAD_DROPS:
            pre_pos, pre_rot = self.tool_for_tile(np.asarray(place[0][1]) - [0.0, 0.0, drop], place[0][2])
            for q_pre in self._postures(pre_pos, pre_rot, q_aside):
                carry, q_end = self._joint_space(q_aside, q_pre)
                rest = []
                if q_end is not None:
                    end_pos, end_rot = env.controller.tool_pose(q_end)
                    rest, q_done = self._cartesian(end_pos, end_rot, q_end, place)
                    if q_done is not None:
                        self.complete, self.failed_at = True, ""
                        return pick + carry + rest
                failures.append(self.failed_at)
                partial = partial if len(partial) > len(pick) else pick + carry + rest  # the nearest posture's try
        self.failed_at = failures[0] if failures else "under the cell: no posture reaches it"
        return partial

    def _pick(self, flat: np.ndarray) -> list[tuple]:
        """Up to the tile's underside on the stand, the cup on and a short lift (out through the open side next)."""
        lifted = self.start + np.array([0.0, 0.0, 0.08])
        return [("under_tile", self.start - [0, 0, 0.06], flat, False, 0, False),
                ("to_underside", self.start - [0, 0, 0.003], flat, False, 0, False),
                ("engage", self.start - [0, 0, 0.003], flat, True, 3, False),
                ("lift", lifted, flat, True, 0, False)]

    def _postures(self, pos: np.ndarray, rot: np.ndarray, q_from: np.ndarray) -> list[np.ndarray]:
        """Joint positions holding the tool at ``pos``/``rot`` with room in every joint, from several IK seeds,
        nearest to ``q_from`` first: where the carry may end."""
        robot = self.env.robot
        toward = float(np.arctan2(pos[1], pos[0]))
        seeds = [q_from] + [np.array([toward, q2, q3, q4, 0.0, q6, q7]) for q2, q3, q4, q6, q7 in
                            itertools.product((0.3, 0.9), (0.0,), (-1.6, 1.6), (-1.2, 1.2), (0.0, 1.5, -1.5))]
        found: list[np.ndarray] = []
        for seed in seeds:
            result = robot.ik.solve(seed, pos - robot.base_pos, rot, restarts=0)
            if not result.converged:
                continue
            for q in twins(result.q_arm, self.env.robot.ik.lower, self.env.robot.ik.upper):
                if self._margin(q) > LIMIT_MARGIN and not any(np.allclose(q, other, atol=0.05) for other in found):
                    found.append(q)
        return sorted(found, key=lambda q: float(np.max(np.abs(q - q_from))))[:MAX_POSTURES]

    def _joint_space(self, q_from: np.ndarray, q_to: np.ndarray) -> tuple[list[Waypoint], np.ndarray | None]:
        """A straight line in joint space, as the tool poses along it (what the env's actions move), each checked
        through the controller's IK and for contact with the tile held."""
        env, a = self.env, self.env.config.actions
        poses = [env.controller.tool_pose(q_from + s * (q_to - q_from))[0] for s in np.linspace(0.0, 1.0, 25)]
        travel = sum(np.linalg.norm(p1 - p0) for p0, p1 in itertools.pairwise(poses))
        steps = int(np.ceil(max(np.max(np.abs(q_to - q_from)) / CARRY_JOINT_STEP, travel / a.move_scale))) or 1
        path, q = [], q_from
        for k in range(1, steps + 1):
            p, r = env.controller.tool_pose(q_from + k / steps * (q_to - q_from))
            q = self._check(q, p, r, "carry", k / steps)
            if q is None:
                return path, None
            path.append(Waypoint(p, r, True, "carry", 0, False, q))
        return path, q

    def _check(self, q: np.ndarray, p: np.ndarray, r: np.ndarray, name: str, s: float) -> np.ndarray | None:
        """The controller's IK for the tool at ``p``/``r`` from ``q``, or None (and why in ``failed_at``) when it
        fails, leaves too little room in a joint or touches the scene."""
        robot = self.env.robot
        ctrl = self.env.controller
        result = robot.ik.solve(q, p - robot.base_pos, r, max_iterations=ctrl.max_iterations, restarts=0,
                                posture=ctrl.posture, posture_cost=ctrl.posture_cost)
        if not result.converged or self._margin(result.q_arm) <= LIMIT_MARGIN:
            self.failed_at = f"{name} {s:.2f}: {'joint limit' if result.converged else 'unreachable'}"
            return None
        tile = (p + self.offset * r[:, 2] + GRIP * r[:, 1], r) if name.startswith(CLEAR_PHASES) else None
        hit = self.env.pose_collides(result.q_arm, tile)
        if hit:
            self.failed_at = f"{name} {s:.2f}: {hit}"
            return None
        return result.q_arm

    def _place(self, thread_yaw: float) -> list[tuple]:
        """The threading, levelling and seating for a tilt about the tool's x at ``thread_yaw``, then letting go."""
        poses = {name: (center, rot) for name, center, rot in install_poses(self.env.config, self.env.layout,
                                                                            thread_yaw)}
        rest, square = poses["seat"]
        flags = {"over_cell": (4, False),  # settle: the tile is 2 mm narrower than the webs' gap
                 "lower": (4, True), "seat": (2, True)}
        return [(name, center, rot, True, *flags.get(name, (0, False))) for name, (center, rot) in poses.items()] + \
            [("release", rest, square, False, 4, False),
             ("retreat", rest - [0, 0, 0.15], square, False, 10**6, False)]

    def _margin(self, q: np.ndarray) -> float:
        ik = self.env.robot.ik
        return float(np.min(np.minimum(q - ik.lower, ik.upper - q)))

    def _cartesian(self, pos, rot, q, phases) -> tuple[list[Waypoint], np.ndarray | None]:
        """Straight lines in pose space through ``phases``, checked through IK from ``q`` (warm-started)."""
        a = self.env.config.actions
        path = []
        for name, center, tile_rot, suction, hold, slow in phases:
            target_pos, target_rot = self.tool_for_tile(np.asarray(center, float), tile_rot)
            turn = Rotation.from_matrix(target_rot @ rot.T).as_rotvec()
            steps = int(np.ceil(max(np.linalg.norm(target_pos - pos) / a.move_scale,
                                    np.linalg.norm(turn) / a.turn_scale) * (2 if slow else 1))) or 1
            slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([rot, target_rot])))
            for k in range(1, steps + 1):
                s = k / steps
                p, r = pos + s * (target_pos - pos), slerp(s).as_matrix()
                if q is not None:
                    q = self._check(q, p, r, name, s)
                last = k == steps
                path.append(Waypoint(p, r, suction, name, hold if last else 0, slow, q))
            pos, rot = target_pos, target_rot
        return path, q

    # ---- acting -------------------------------------------------------------------------------
    def carry_end(self) -> int:
        """The index of the carry's last waypoint: where the arm holds the tile tilted under the target cell, and
        the part of the skill that a policy learns begins (the threading). -1 when the plan has none."""
        return max((k for k, w in enumerate(self.path) if w.phase == "carry"), default=-1)

    def skip_to(self, index: int) -> None:
        """Go on from waypoint ``index`` as if the path up to it had been followed (the env put the arm there)."""
        self.index, self.waited = index, 0

    @property
    def phase(self) -> str:
        return self.path[min(self.index, len(self.path) - 1)].phase

    def action(self) -> np.ndarray:
        env, a = self.env, self.env.config.actions
        point = self.path[min(self.index, len(self.path) - 1)]
        ctrl = env.controller
        dpos = point.pos - ctrl.target_pos
        drot = Rotation.from_matrix(point.rot @ ctrl.target_rot.T).as_rotvec()
        arrived = np.linalg.norm(dpos) < self.arrival[0] and np.linalg.norm(drot) < self.arrival[1]
        if arrived:
            if self.waited >= point.hold and self.index + 1 < len(self.path):
                self.index, self.waited = self.index + 1, 0
                point = self.path[self.index]
                dpos = point.pos - ctrl.target_pos
                drot = Rotation.from_matrix(point.rot @ ctrl.target_rot.T).as_rotvec()
            else:
                self.waited += 1
        speed = 0.5 if point.slow else 1.0
        if a.frame == "tool":  # the env turns tool-frame actions into world ones with the same rotation
            dpos, drot = ctrl.target_rot.T @ dpos, ctrl.target_rot.T @ drot
        largest = max(np.max(np.abs(dpos)) / a.move_scale, np.max(np.abs(drot)) / a.turn_scale, 1e-9)
        scale = min(1.0, speed / largest)
        return np.array([*(dpos / a.move_scale * scale), *(drot / a.turn_scale * scale),
                         1.0 if point.suction else -1.0], np.float32)
