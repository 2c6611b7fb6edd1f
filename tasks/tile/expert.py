"""The scripted IK expert: how a tile goes into a suspended ceiling, as a path of tool poses.

Under the tile on the cart, up to its underside, the cup on, a short lift and out through the cart's open
side; then, in joint space, to under the target cell, turned 45 degrees to the grid and tilted, so that the
line where the tile crosses the flanges' plane runs along the cell's diagonal (0.83 m) instead of its side
(0.586 m); slid up along its own plane through the cell until it is clear of the webs; levelled, turned back
square to the grid, centred over the cell, lowered onto the flanges; the cup off, and the arm down.

The path is planned once per episode: Cartesian where the tile's way matters (picking, threading, seating),
joint space for the long carry in between, whose end posture is searched over IK seeds until the rest of
the path stays inside the joint limits. The actions are the env's own (pose deltas, scaled and clipped),
so what the expert does a policy can do.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

if TYPE_CHECKING:
    from skillforge.tasks.tile.env import TileEnv

THREAD_YAW = np.pi / 4  # the tile's edges along the cell's diagonals while it crosses the flanges' plane
THREAD_TILT = np.radians(35.0)
WEB_MARGIN = 0.03  # how far past the webs' top the tile's low edge goes before levelling (m)
GRIP = 0.18  # the cup holds the tile this far from its centre (on the tool's -y side), as a person holds it low
LIMIT_MARGIN = 0.08  # rad: a planned posture keeps every joint this far inside its range


def reach_yaw(point: np.ndarray, far: bool) -> float:
    """The tool yaw that puts the cup on the tile's half far from the robot's base at ``point`` (``far``) or near
    it: the wrist stays where it has room to bend, near when the tile is low and far out (on the cart), far when
    it is up under the grid."""
    x, y = float(point[0]), float(point[1])
    return float(np.arctan2(x, -y)) if far else float(np.arctan2(-x, y))


def tool_rotation(yaw: float, tilt: float = 0.0) -> np.ndarray:
    """The tool pointing up (its z the tile's normal), turned by ``yaw`` about world z and tilted by ``tilt``
    about its own x: a tile held flat on the pads has exactly this orientation."""
    return Rotation.from_euler("z", yaw).as_matrix() @ Rotation.from_euler("x", tilt).as_matrix()


def near_yaw(yaw: float, preferred: float) -> float:
    """``yaw`` turned by the quarter turn nearest ``preferred``: a square tile looks the same every 90 degrees."""
    quarter = np.pi / 2
    return float(yaw + quarter * np.round((preferred - yaw) / quarter))


@dataclass(frozen=True)
class Waypoint:
    pos: np.ndarray
    rot: np.ndarray
    suction: bool
    phase: str
    hold: int = 0  # steps to stay once there
    slow: bool = False


class TileExpert:
    """Follows a planned waypoint path with the env's own actions; one per episode, made on the first call."""

    def __init__(self, env: TileEnv) -> None:
        self.env = env
        cfg = env.config
        self.offset = env.robot.description.tool.pad_reach + cfg.tile.thickness / 2  # TCP -> tile's mid-plane
        self.cell = env.layout.cell_center(cfg)
        self.start = env.layout.tile_start.copy()
        self.failed_at = ""  # where planning found the path leaving the arm's reach, if it did
        self.path = self._plan()
        self.index, self.waited = 0, 0

    # ---- planning -----------------------------------------------------------------------------
    def tool_for_tile(self, center: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool pose holding a tile with this centre and orientation (the cup GRIP off centre, on the tool's -y)."""
        return center - self.offset * rot[:, 2] - GRIP * rot[:, 1], rot

    def _plan(self) -> list[Waypoint]:
        env, cfg, cell = self.env, self.env.config, self.cell
        start_yaw = near_yaw(env.layout.tile_yaw, reach_yaw(self.start, far=False))
        thread_yaw = near_yaw(THREAD_YAW, reach_yaw(cell, far=True))
        flat, tilted = tool_rotation(start_yaw), tool_rotation(thread_yaw, THREAD_TILT)
        square, level = tool_rotation(near_yaw(0.0, thread_yaw)), tool_rotation(thread_yaw)
        v, half = tilted[:, 1], cfg.tile.size / 2  # the tilted tile's in-plane up direction
        below = cell - (half + 0.03) * v  # its top edge 3 cm under the flanges' plane
        above = cell + (half + (cfg.grid.web_height + WEB_MARGIN) / np.sin(THREAD_TILT)) * v  # low edge past the webs
        high = np.array([cell[0], cell[1], above[2]])
        rest = np.array([cell[0], cell[1], cell[2] + cfg.tile.thickness / 2 + 0.001])
        lifted = self.start + np.array([0.0, 0.0, 0.03])
        aside = lifted + np.array([0.0, 0.3, 0.0])  # the hand out through the cart frame's open side
        pick = [("under_tile", self.start - [0, 0, 0.06], flat, False, 0, False),
                ("to_underside", self.start - [0, 0, 0.003], flat, False, 0, False),
                ("engage", self.start - [0, 0, 0.003], flat, True, 3, False),
                ("lift", lifted, flat, True, 0, False),
                ("aside", aside, flat, True, 0, False)]
        place = [("thread_start", below, tilted, True, 0, False),
                 ("thread", above, tilted, True, 0, False),
                 ("level", above, level, True, 0, False),
                 ("square", above, square, True, 0, False),
                 ("over_cell", high, square, True, 0, False),
                 ("lower", rest + [0, 0, 0.02], square, True, 0, False),
                 ("seat", rest, square, True, 2, True),
                 ("release", rest, square, False, 4, False),
                 ("retreat", rest - [0, 0, 0.15], square, False, 10**6, False)]
        q = env.arm_qpos()
        pos, rot = env.controller.tool_pose(q)
        path, q = self._cartesian(pos, rot, q, pick)
        if q is None:
            return path  # the pick itself leaves the joint ranges: the expert tries, and the episode shows it
        carry_to = self.tool_for_tile(below - np.array([0.0, 0.0, 0.08]), tilted)
        for seed in self._seeds(carry_to):
            carry = self._joint_space(q, seed, carry_to)
            if carry is None:
                continue
            rest_path, q_end = self._cartesian(carry_to[0], carry_to[1], carry[1], place)
            if q_end is not None:
                return path + carry[0] + rest_path
        return path  # no posture found: the expert lifts the tile and stops (the episode fails)

    def _seeds(self, pose: tuple[np.ndarray, np.ndarray]):
        """IK solutions for ``pose`` from a spread of postures, the roomiest (joint-limit margin) first."""
        robot, found = self.env.robot, []
        toward = float(np.arctan2(pose[0][1], pose[0][0]))
        for q2, q4, q6, q7 in itertools.product((-0.4, 0.2, 0.7), (-1.8, -1.2, 1.2), (-1.2, 1.2), (-1.5, 0.0, 1.5)):
            seed = np.array([toward, q2, 0.0, q4, 0.0, q6, q7])
            result = robot.ik.solve(seed, pose[0] - robot.base_pos, pose[1], restarts=0)
            if result.converged:
                found.append((self._margin(result.q_arm), result.q_arm))
        return [q for margin, q in sorted(found, key=lambda item: -item[0]) if margin > LIMIT_MARGIN]

    def _margin(self, q: np.ndarray) -> float:
        ik = self.env.robot.ik
        return float(np.min(np.minimum(q - ik.lower, ik.upper - q)))

    def _cartesian(self, pos, rot, q, phases) -> tuple[list[Waypoint], np.ndarray | None]:
        """Straight lines in pose space through ``phases``, checked through IK from ``q`` (warm-started)."""
        robot, a = self.env.robot, self.env.config.actions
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
                    result = robot.ik.solve(q, p - robot.base_pos, r, max_iterations=30, restarts=0)
                    q = result.q_arm if result.converged and self._margin(result.q_arm) > 0.02 else None
                    if q is None:
                        self.failed_at = f"{name} {s:.2f}: {'joint limit' if result.converged else 'unreachable'}"
                last = k == steps
                path.append(Waypoint(p, r, suction, name, hold if last else 0, slow))
            pos, rot = target_pos, target_rot
        return path, q

    def _joint_space(self, q_from: np.ndarray, q_to: np.ndarray, pose) -> tuple[list[Waypoint], np.ndarray] | None:
        """Poses along a straight line in joint space; None if the tile would touch the ceiling on the way."""
        steps = int(np.ceil(np.max(np.abs(q_to - q_from)) / 0.04)) + 1
        half, ceiling = self.env.config.tile.size / 2, self.cell[2] - 0.02
        path = []
        for k in range(1, steps + 1):
            q = q_from + (k / steps) * (q_to - q_from)
            pos, rot = self.env.controller.tool_pose(q)
            center = pos + self.offset * rot[:, 2] + GRIP * rot[:, 1]
            corners = [center + sx * half * rot[:, 0] + sy * half * rot[:, 1] for sx in (-1, 1) for sy in (-1, 1)]
            if max(c[2] for c in corners) > ceiling:
                return None
            path.append(Waypoint(pos, rot, True, "carry"))
        return path, q_to

    # ---- acting -------------------------------------------------------------------------------
    @property
    def phase(self) -> str:
        return self.path[min(self.index, len(self.path) - 1)].phase

    def action(self) -> np.ndarray:
        env, a = self.env, self.env.config.actions
        point = self.path[min(self.index, len(self.path) - 1)]
        ctrl = env.controller
        dpos = point.pos - ctrl.target_pos
        drot = Rotation.from_matrix(point.rot @ ctrl.target_rot.T).as_rotvec()
        arrived = np.linalg.norm(dpos) < 2e-3 and np.linalg.norm(drot) < 1e-2
        if arrived:
            if self.waited >= point.hold and self.index + 1 < len(self.path):
                self.index, self.waited = self.index + 1, 0
                point = self.path[self.index]
                dpos = point.pos - ctrl.target_pos
                drot = Rotation.from_matrix(point.rot @ ctrl.target_rot.T).as_rotvec()
            else:
                self.waited += 1
        speed = 0.5 if point.slow else 1.0
        largest = max(np.max(np.abs(dpos)) / a.move_scale, np.max(np.abs(drot)) / a.turn_scale, 1e-9)
        scale = min(1.0, speed / largest)
        return np.array([*(dpos / a.move_scale * scale), *(drot / a.turn_scale * scale),
                         1.0 if point.suction else -1.0], np.float32)
