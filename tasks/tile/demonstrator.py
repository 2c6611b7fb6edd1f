"""The demonstrator: a person's two hands install the tile while the robot stands by, filmed by the site cameras.

Not the robot: the hands hold the tile from below near its low edge and carry it along the same way in (tilt,
slide up through the cell, level, lower; ``install_poses``) with a person's variation: a different tilt, crossing
line, grip, path through the air and pace in every demonstration, each move a minimum-jerk stroke of its own
duration. The hands move the tile kinematically (a person's grip does not slip) until they let go over the
flanges; from there physics settles it. Each demonstration is then time-normalised: ``frames`` images at equal
times from the first touch to rest, whatever its length, as the context-translation method assumes.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from skillforge.demos.recording import Demonstration
from skillforge.render import CameraRenderer
from skillforge.tasks.tile.expert import install_poses, near_yaw, thread_axis_yaw, tool_rotation
from skillforge.tasks.tile.scene import PARKED

if TYPE_CHECKING:
    from skillforge.tasks.tile.env import TileEnv

HANDS_START = np.array([0.62, -0.38, 0.55])  # where the person's hands wait, low beside the stand (world, m)
PATH_STEP = 0.01  # the tile's path is checked for contact at least this often (m)


@dataclass(frozen=True)
class Style:
    """One demonstration's human variation."""

    tilt_deg: float  # how steeply the tile is tipped to pass the flanges
    shift: float  # where its plane crosses the flanges' plane, off the cell's centre toward its low side (m)
    web_margin: float  # how far past the webs the low edge goes before levelling (m)
    grip: float  # the hands' distance from the tile's centre toward its low edge (m)
    drop: float  # how far under the cell the carry ends, before the rise into the threading (m)
    bulge: np.ndarray  # the carry's path through the air bends by this at its middle (m, world)
    durations: dict[str, float]  # seconds per stroke

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Style:
        spans = {"reach": (0.8, 1.4), "lift": (0.4, 0.8), "out": (0.6, 1.1), "carry": (1.2, 2.2), "rise": (0.3, 0.7),
                 "thread": (0.8, 1.6), "level": (0.5, 1.0), "square": (0.3, 0.7), "over_cell": (0.4, 0.9),
                 "lower": (0.4, 0.8), "let_go": (0.5, 0.9), "rest": (0.4, 0.8)}
        return cls(tilt_deg=float(rng.uniform(30.0, 38.0)), shift=float(rng.uniform(0.04, 0.06)),
                   web_margin=float(rng.uniform(0.02, 0.04)), grip=float(rng.uniform(0.12, 0.18)),
                   drop=float(rng.uniform(0.05, 0.15)),
                   bulge=rng.uniform([-0.06, -0.06, 0.0], [0.06, 0.06, 0.08]),
                   durations={name: float(rng.uniform(*span)) for name, span in spans.items()})


@dataclass
class Stroke:
    """One move: the tile's centre and rotation from the previous stroke's end through ``points`` (each a pose),
    minimum-jerk in time; ``held`` whether the hands carry the tile (else physics has it)."""

    name: str
    duration: float
    points: list[tuple[np.ndarray, np.ndarray]]
    held: bool = True
    hands: list[np.ndarray] = field(default_factory=list)  # the hands' positions instead, while the tile stays


def minimum_jerk(s: float) -> float:
    """The smooth 0 -> 1 profile of a practised human reach (zero speed and acceleration at both ends)."""
    s = min(max(s, 0.0), 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)


class TileDemonstrator:
    """Plans and films one demonstration in the env's current context (call after ``env.reset``)."""

    def __init__(self, env: TileEnv, viewing_size: int = 240) -> None:
        self.env = env
        self.viewing_size = viewing_size
        self.views = tuple(env.config.views.names)
        self.viewer = CameraRenderer(env.model, {name: (viewing_size, viewing_size) for name in self.views}) \
            if viewing_size else None

    # ---- the path ------------------------------------------------------------------------------
    def strokes(self, style: Style) -> list[Stroke]:
        env, cfg = self.env, self.env.config
        layout = env.layout
        cell = layout.cell_center(cfg)
        thread_yaw = near_yaw(layout.grid_yaw + np.pi / 4, thread_axis_yaw(cell[:2]))
        way = install_poses(cfg, layout, thread_yaw, tilt=np.radians(style.tilt_deg), shift=style.shift,
                            web_margin=style.web_margin)
        start, start_rot = env.world.tile_pose(env.data)
        flat = tool_rotation(near_yaw(float(Rotation.from_matrix(start_rot).as_euler("zyx")[0]), thread_yaw))
        open_side = np.array([-np.sin(cfg.stand.yaw), np.cos(cfg.stand.yaw), 0.0])
        lifted = start + [0.0, 0.0, 0.06]
        out = lifted + 0.35 * open_side
        thread_start, tilted = way[0][1], way[0][2]
        pre = thread_start - [0.0, 0.0, style.drop]
        middle = (out + pre) / 2 + style.bulge
        rest, square = way[-1][1], way[-1][2]
        d = style.durations
        levels = [(c, r) for name, c, r in way if name.startswith("level")]
        grip_point = self.hands_pose(start, flat, style)[0]
        return [Stroke("reach", d["reach"], [], held=False, hands=[HANDS_START, grip_point - [0, 0, 0.08], grip_point]),
                Stroke("lift", d["lift"], [(lifted, flat)]),
                Stroke("out", d["out"], [(out, flat)]),
                Stroke("carry", d["carry"], [(middle, _halfway(flat, tilted)), (pre, tilted)]),
                Stroke("rise", d["rise"], [(thread_start, tilted)]),
                Stroke("thread", d["thread"], [(way[1][1], way[1][2])]),
                Stroke("level", d["level"], levels),
                Stroke("square", d["square"], [(way[-4][1], way[-4][2])]),
                Stroke("over_cell", d["over_cell"], [(way[-3][1], way[-3][2])]),
                Stroke("lower", d["lower"], [(way[-2][1], way[-2][2]), (rest, square)]),
                Stroke("let_go", d["let_go"], [], held=False,
                       hands=[self.hands_pose(rest, square, style)[0] - [0.0, 0.0, 0.25]]),
                Stroke("rest", d["rest"], [], held=False)]

    def hands_pose(self, center: np.ndarray, rot: np.ndarray, style: Style) -> tuple[np.ndarray, np.ndarray]:
        """Where the hands' frame is when they hold a tile at this pose: under it, ``grip`` toward its low edge."""
        under = -self.env.config.tile.thickness / 2
        return center + rot @ np.array([0.0, -style.grip, under]), rot

    # ---- filming -------------------------------------------------------------------------------
    def demonstrate(self, frames: int, rng: np.random.Generator, tries: int = 5) -> Demonstration:
        """A demonstration in the current context; styles whose path would touch the scene are redrawn."""
        env = self.env
        saved = (env.data.qpos.copy(), env.data.qvel.copy(), env.data.mocap_pos.copy(), env.data.mocap_quat.copy())
        for _ in range(tries):
            style = Style.sample(rng)
            strokes = self.strokes(style)
            hit = self.path_contact(strokes)
            if not hit:
                return self._film(strokes, style, frames)
            env.data.qpos[:], env.data.qvel[:], env.data.mocap_pos[:], env.data.mocap_quat[:] = saved
            mujoco.mj_forward(env.model, env.data)
        raise RuntimeError(f"the demonstrator found no way in that misses the scene in {tries} styles (last: {hit}); "
                           "this context is outside what the task's config allows")

    def path_contact(self, strokes: list[Stroke]) -> str:
        """The first thing the carried tile would touch on its way (the stand while it leaves it, the flanges while
        it is set down excepted), or ""."""
        env = self.env
        q = env.arm_qpos()
        pos, rot = env.world.tile_pose(env.data)
        for stroke in strokes:
            if not stroke.held or not stroke.points:
                continue
            for point, point_rot in stroke.points:
                steps = max(2, int(np.ceil(np.linalg.norm(point - pos) / PATH_STEP)))
                slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([rot, point_rot])))
                for s in np.linspace(0.0, 1.0, steps)[1:]:
                    if stroke.name in ("lift", "lower"):
                        continue  # leaving the stand, settling on the flanges: contact is the point
                    hit = self._tile_contact(q, pos + s * (point - pos), slerp(s).as_matrix())
                    if hit:
                        return f"{stroke.name}: {hit}"
                pos, rot = point, point_rot
        return ""

    def _tile_contact(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> str:
        env, world = self.env, self.env.world
        saved = env.data.qpos.copy()
        world.set_tile_pose(env.data, pos, rot)
        mujoco.mj_forward(env.model, env.data)
        hit = ""
        for c in env.data.contact[:env.data.ncon]:
            if world.tile_geom in (c.geom1, c.geom2):
                hit = f"{env.model.geom(c.geom1).name}|{env.model.geom(c.geom2).name}"
                break
        env.data.qpos[:] = saved
        mujoco.mj_forward(env.model, env.data)
        return hit

    def _film(self, strokes: list[Stroke], style: Style, frames: int) -> Demonstration:
        env, world, data = self.env, self.env.world, self.env.data
        env.set_arm_targets(env.arm_qpos())  # the robot stands by
        starts = np.cumsum([0.0] + [s.duration for s in strokes])
        times = np.linspace(0.0, starts[-1], frames)
        # each stroke's first tile pose and hands position, chained from the stroke before
        tile_pos, tile_rot = world.tile_pose(data)
        hands = HANDS_START.copy()
        begins = []
        for stroke in strokes:
            begins.append((tile_pos, tile_rot, hands))
            if stroke.held and stroke.points:
                tile_pos, tile_rot = _along(tile_pos, tile_rot, stroke.points, 1.0)
                hands = self.hands_pose(tile_pos, tile_rot, style)[0]
            elif stroke.hands:
                hands = np.asarray(stroke.hands[-1], dtype=float)
        images: dict[str, list] = {v: [] for v in self.views}
        viewing: dict[str, list] = {v: [] for v in self.views}
        rows: dict[str, list] = {k: [] for k in ("time", "tile_pos", "tile_quat", "hands_pos", "stroke")}
        released: tuple[float, float] | None = None  # (demo time, sim time) when the hands let go
        for time in times:
            index = min(int(np.searchsorted(starts, time, side="right")) - 1, len(strokes) - 1)
            stroke, (pos0, rot0, hands0) = strokes[index], begins[index]
            s = minimum_jerk((time - starts[index]) / stroke.duration)
            hands_rot = rot0
            if stroke.held and stroke.points:
                tile_pos, tile_rot = _along(pos0, rot0, stroke.points, s)
                world.set_tile_pose(data, tile_pos, tile_rot)
                hands, hands_rot = self.hands_pose(tile_pos, tile_rot, style)
            else:
                hands = _along(hands0, rot0, [(np.asarray(p, float), rot0) for p in stroke.hands], s)[0] \
                    if stroke.hands else hands0
                if stroke.name in ("let_go", "rest"):  # physics has the tile from the moment the hands let go
                    if released is None:
                        let_go = strokes.index(next(x for x in strokes if x.name == "let_go"))
                        world.set_tile_pose(data, *begins[let_go][:2])
                        released = (float(starts[let_go]), float(data.time))
                    while data.time < released[1] + (time - released[0]):
                        mujoco.mj_step(env.model, data)
            data.mocap_pos[world.hands_mocap] = hands
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, np.asarray(hands_rot, dtype=float).ravel())
            data.mocap_quat[world.hands_mocap] = quat
            mujoco.mj_forward(env.model, data)
            self._record(images, viewing, rows, float(time), stroke.name)
        installed, _ = env._installed()
        data.mocap_pos[world.hands_mocap] = PARKED
        return Demonstration(images={v: np.stack(images[v]) for v in self.views},
                             viewing={v: np.stack(viewing[v]) for v in self.views} if self.viewer else {},
                             truth=self.truth(rows), success=bool(installed), style=dataclasses.asdict(style))

    def _record(self, images, viewing, rows, time: float, stroke: str) -> None:
        env, data = self.env, self.env.data
        rendered = env.render_cameras()
        for v in self.views:
            images[v].append(rendered[v])
            if self.viewer is not None:
                viewing[v].append(self.viewer.render(data, v))
        pos, rot = env.world.tile_pose(data)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        rows["time"].append(time)
        rows["tile_pos"].append(pos)
        rows["tile_quat"].append(quat)
        rows["hands_pos"].append(data.mocap_pos[env.world.hands_mocap].copy())
        rows["stroke"].append(stroke)

    def truth(self, rows: dict[str, list]) -> dict[str, Any]:
        """Per frame: time, tile pose, hands, stroke, and per view the tile's and the cell's centres in pixels; per
        episode: the target cell, the grid, each camera (position, rotation, field of view)."""
        env, cfg = self.env, self.env.config
        layout = env.layout
        cell = layout.cell_center(cfg)
        size = cfg.views.image_size
        cameras = {v: camera_of(env.model, env.data, v) for v in self.views}
        tile = np.asarray(rows["tile_pos"])
        return {"time": np.asarray(rows["time"]), "tile_pos": tile, "tile_quat": np.asarray(rows["tile_quat"]),
                "hands_pos": np.asarray(rows["hands_pos"]), "stroke": list(rows["stroke"]),
                "cell_center": cell, "cell_index": list(layout.target), "grid_offset": layout.grid_offset,
                "grid_yaw": layout.grid_yaw, "tile_start": layout.tile_start, "cameras": cameras,
                "tile_px": {v: project(tile, cameras[v], size) for v in self.views},
                "cell_px": {v: project(cell[None], cameras[v], size)[0] for v in self.views}}


def camera_of(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> dict[str, Any]:
    cam = model.camera(name).id
    return {"pos": data.cam_xpos[cam].copy(), "xmat": data.cam_xmat[cam].reshape(3, 3).copy(),
            "fovy": float(model.cam_fovy[cam])}


def project(points: np.ndarray, camera: dict[str, Any], size: int) -> np.ndarray:
    """World points (N, 3) to pixel coordinates (N, 2: column, row) in a ``size`` x ``size`` image of ``camera``
    (MuJoCo's: looking down its -z, y up)."""
    local = (np.asarray(points, dtype=float) - camera["pos"]) @ camera["xmat"]
    focal = (size / 2) / np.tan(np.radians(camera["fovy"]) / 2)
    depth = -local[:, 2]
    return np.stack([size / 2 + focal * local[:, 0] / depth, size / 2 - focal * local[:, 1] / depth], axis=1)


def _halfway(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([a, b])))(0.5).as_matrix()


def _along(pos: np.ndarray, rot: np.ndarray, points: list[tuple[np.ndarray, np.ndarray]],
           s: float) -> tuple[np.ndarray, np.ndarray]:
    """The pose at fraction ``s`` of the polyline from (pos, rot) through ``points``, by length (a radian of turn
    counting as 0.2 m, so a turn in place takes time too)."""
    poses = [(np.asarray(pos, dtype=float), rot)] + [(np.asarray(p, dtype=float), r) for p, r in points]
    legs = list(itertools.pairwise(poses))
    lengths = [np.linalg.norm(b[0] - a[0]) + 0.2 * np.linalg.norm(Rotation.from_matrix(b[1] @ a[1].T).as_rotvec())
               + 1e-9 for a, b in legs]
    at = min(max(s, 0.0), 1.0) * sum(lengths)
    for ((p0, r0), (p1, r1)), length in zip(legs, lengths, strict=True):
        if at <= length:
            f = at / length
            return p0 + f * (p1 - p0), Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([r0, r1])))(f).as_matrix()
        at -= length
    return poses[-1]
