"""The scripted IK expert: how a tile goes into a suspended ceiling, as a path of tool poses.

Under the tile on the cart, up to its underside, the cup on, a short lift and out through the cart's open
side; then, in joint space, to under the target cell, turned 45 degrees to the grid and tilted about the
cell's diagonal (the grid is hung so that the diagonal points at the robot), so that the line where the tile
crosses the flanges' plane runs along that diagonal (0.83 m) instead of a side (0.586 m); slid up along its own
plane through the cell (sideways to the robot, so the reach hardly changes) until it is clear of the webs;
levelled by a turn about its low edge, turned square to the grid, centred over the cell, lowered onto the
flanges; the cup off, and the arm down.

The path is planned once per episode: Cartesian where the tile's way matters (picking, threading, seating),
joint space for the long carry in between, whose end posture is searched over IK seeds until the rest of
the path stays inside the joint limits. The actions are the env's own (pose deltas, scaled and clipped),
so what the expert does a policy can do.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

if TYPE_CHECKING:
    from skillforge.tasks.tile.env import TileEnv

THREAD_YAW = np.pi / 4  # the tile's edges along the cell's diagonals while it crosses the flanges' plane
THREAD_TILT = np.radians(30.0)
THREAD_PHI = 0.5  # rad: the tile slides up toward the robot, turned this much off the line of reach, so the rise
# (0.37 m) and the travel (0.65 m) follow the band where the iiwa holds a tool pointing up with room in every joint
WEB_MARGIN = 0.03  # how far past the webs' top the tile's low edge goes before levelling (m)
THREAD_SHIFT = 0.05  # the crossing line sits this far on the tile's low side of the diagonal: the strip of tile
# between the flanges' plane and the webs' top (0.1 m wide at a 20 degree tilt) then stays over the opening
GRIP = 0.0  # the cup holds the tile this far from its centre, on the tool's -y side
LIMIT_MARGIN = 0.15  # rad: a planned posture keeps every joint this far inside its range (execution lags)


def reach_yaw(point: np.ndarray, far: bool) -> float:
    """The tool yaw that puts the cup on the tile's half far from the robot's base at ``point`` (``far``) or near
    it: the wrist stays where it has room to bend, near when the tile is low and far out (on the cart), far when
    it is up under the grid."""
    x, y = float(point[0]), float(point[1])
    return float(np.arctan2(x, -y)) if far else float(np.arctan2(-x, y))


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
        self.complete = False  # the whole path stays inside the joint ranges
        self.path = self._plan()
        self.index, self.waited = 0, 0

    # ---- planning -----------------------------------------------------------------------------
    def tool_for_tile(self, center: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool pose holding a tile with this centre and orientation (the cup GRIP off centre, on the tool's -y)."""
        return center - self.offset * rot[:, 2] - GRIP * rot[:, 1], rot

    def _plan(self) -> list[Waypoint]:
        """The whole path from the arm's posture now, Cartesian, each pose checked through IK (warm-started, as
        the controller will solve it); ``complete`` says whether all of it stays inside the joint ranges."""
        env = self.env
        q = env.arm_qpos()
        pos, rot = env.controller.tool_pose(q)
        start_yaw = float(Rotation.from_matrix(rot).as_euler("zyx")[0])  # the env put the tool square to the tile
        # the tilt axis along the cell's diagonal nearest the ideal one (the grid hangs within a few degrees of it)
        thread_yaw = near_yaw(self.env.layout.grid_yaw + np.pi / 4, thread_axis_yaw(self.cell[:2]))
        path, q_end = self._cartesian(pos, rot, q, self._pick(tool_rotation(start_yaw), thread_yaw) +
                                      self._place(thread_yaw))
        self.complete = q_end is not None
        return path

    def _pick(self, flat: np.ndarray, thread_yaw: float) -> list[tuple]:
        """Off the cart, out through its open side, then round the robot on an arc at the cart's reach to under
        the cell, the tile turning and, once clear of the cart, tilting on the way."""
        cfg = self.env.config
        lifted = self.start + np.array([0.0, 0.0, 0.03])
        open_side = np.array([-np.sin(cfg.stand.yaw), np.cos(cfg.stand.yaw), 0.0])  # the cart's local +y
        aside = lifted + 0.40 * open_side  # the hand out of the frame
        tilted = tool_rotation(thread_yaw, THREAD_TILT)
        below = self._thread_points(tilted)[0]
        arc = []
        a0, a1 = np.arctan2(aside[1], aside[0]), np.arctan2(below[1], below[0])
        r0, r1 = np.linalg.norm(aside[:2]), np.linalg.norm(below[:2])
        start_yaw = float(Rotation.from_matrix(flat).as_euler("zyx")[0])
        count = max(2, int(np.ceil(abs(a1 - a0) / 0.12)))
        for k in range(1, count + 1):
            f = k / count
            a, r = a0 + f * (a1 - a0), r0 + f * (r1 - r0)
            z = aside[2] + f * (below[2] - aside[2])
            tilt = THREAD_TILT * max(0.0, (f - 0.5) / 0.5)  # level over the cart, tilted by the end
            yaw = start_yaw + f * (thread_yaw - start_yaw)
            arc.append((f"carry{k}", np.array([r * np.cos(a), r * np.sin(a), z]), tool_rotation(yaw, tilt), True, 0,
                        False))
        return [("under_tile", self.start - [0, 0, 0.06], flat, False, 0, False),
                ("to_underside", self.start - [0, 0, 0.003], flat, False, 0, False),
                ("engage", self.start - [0, 0, 0.003], flat, True, 3, False),
                ("lift", lifted, flat, True, 0, False),
                ("aside", aside, flat, True, 0, False),
                *arc]

    def _thread_points(self, tilted: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the tile's centre starts and ends its slide up through the cell, and the line it crosses at."""
        cfg, cell = self.env.config, self.cell
        v, half = tilted[:, 1], cfg.tile.size / 2  # the tilted tile's in-plane up direction
        v_flat = np.array([v[0], v[1], 0.0]) / np.linalg.norm(v[:2])
        line = cell - THREAD_SHIFT * v_flat  # where it crosses the flanges' plane
        below = line - (half + 0.03) * v  # its top edge 3 cm under the flanges' plane
        above = line + (half + (cfg.grid.web_height + WEB_MARGIN) / np.sin(THREAD_TILT)) * v  # low edge past the webs
        return below, above, line

    def _place(self, thread_yaw: float) -> list[tuple]:
        """The threading, levelling and seating for a tilt about the tool's x at ``thread_yaw``."""
        cfg, cell, layout = self.env.config, self.cell, self.env.layout
        tilted = tool_rotation(thread_yaw, THREAD_TILT)
        v, half = tilted[:, 1], cfg.tile.size / 2
        below, above, _ = self._thread_points(tilted)
        low_edge = above - half * v
        v_flat = np.array([v[0], v[1], 0.0]) / np.linalg.norm(v[:2])
        levelled = low_edge + half * v_flat  # turned about the low edge: the tile flat just above the webs
        square = tool_rotation(near_yaw(layout.grid_yaw, thread_yaw))
        over = np.array([cell[0], cell[1], levelled[2]])
        rest = np.array([cell[0], cell[1], cell[2] + cfg.tile.thickness / 2 + 0.001])
        turns = [(f"level{k}", low_edge + half * (np.cos(t) * v_flat + np.sin(t) * np.array([0, 0, 1.0])),
                  tool_rotation(thread_yaw, t), True, 0, False) for k, t in enumerate(np.linspace(THREAD_TILT, 0, 6)[1:])]
        return [("thread_start", below, tilted, True, 0, False),
                ("thread", above, tilted, True, 0, False),
                *turns,
                ("square", levelled, square, True, 0, False),
                ("over_cell", over, square, True, 0, False),
                ("lower", rest + [0, 0, 0.02], square, True, 0, False),
                ("seat", rest, square, True, 2, True),
                ("release", rest, square, False, 4, False),
                ("retreat", rest - [0, 0, 0.15], square, False, 10**6, False)]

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
                    result = robot.ik.solve(q, p - robot.base_pos, r, max_iterations=self.env.controller.max_iterations,
                                            restarts=0)
                    q = result.q_arm if result.converged and self._margin(result.q_arm) > LIMIT_MARGIN else None
                    if q is None:
                        self.failed_at = f"{name} {s:.2f}: {'joint limit' if result.converged else 'unreachable'}"
                last = k == steps
                path.append(Waypoint(p, r, suction, name, hold if last else 0, slow))
            pos, rot = target_pos, target_rot
        return path, q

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
