"""The tile world in MjSpec: a lift platform's deck, a tile stand, a suspended ceiling and its lights.

The ceiling (T-bars, the tiles already installed, the dark slab above) hangs from one mocap body, so
each episode moves the whole grid (its offset) without a recompile; the target cell is the one cell
whose installed tile is taken out (hidden, contacts off). Everything a camera shows can be recoloured
per episode from the compiled model (``Look``). The robot and the demonstrator's hands are added by
their own code: this module is the world they share.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from skillforge.tasks.tile.config import TileTaskConfig

_GEOM = mujoco.mjtGeom
CEILING = "ceiling"
TILE = "tile"
STAND = "stand"
DISTRACTOR = "distractor"
MAX_DISTRACTORS = 4
MATTE = "matte"  # the material of what the judge reads by colour: no highlight
PARKED = np.array([0.0, 0.0, -5.0])  # where an unused distractor waits, below the floor

# Colours the detector relies on: the new tile is magenta, the installed ones are pale, the slab behind an empty
# cell is dark (the robot is orange). Look keeps every random colour inside its band.
NEW_TILE_RGBA = (0.9, 0.3, 0.75, 1.0)
INSTALLED_RGBA = (0.88, 0.88, 0.84, 1.0)
SLAB_RGBA = (0.06, 0.06, 0.07, 1.0)
GRID_RGBA = (0.75, 0.75, 0.78, 1.0)
DECK_RGBA = (0.35, 0.37, 0.4, 1.0)
STAND_RGBA = (0.2, 0.3, 0.55, 1.0)
SKIN_RGBA = (0.87, 0.68, 0.56, 1.0)
SLEEVE_RGBA = (0.25, 0.33, 0.45, 1.0)
HANDS = "hands"


@dataclass(frozen=True)
class Layout:
    """One episode's ceiling: where the grid is, which cell is the target, where the tile starts."""

    grid_offset: np.ndarray  # world xy of the grid's centre
    grid_yaw: float  # the grid's runners' direction (rad, about world z)
    target: tuple[int, int]  # cell index (along the grid's x, along its y)
    tile_start: np.ndarray  # world xyz of the tile centre on the stand
    tile_yaw: float

    def cell_center(self, cfg: TileTaskConfig, cell: tuple[int, int] | None = None) -> np.ndarray:
        """World position of a cell's centre on the flanges' top plane (the target's by default)."""
        return np.array([*(self.grid_offset + _turn(self.grid_yaw) @ _local(cfg, self.target if cell is None else cell)),
                         cfg.grid.height])


def empty_cells(cfg: TileTaskConfig, layout: Layout) -> set[tuple[int, int]]:
    """The cells without an installed tile: the target, and with ``grid.open_beyond`` the three beyond it along the
    tile's way in (the direction it slides up in, in the grid's frame), over which it is levelled and squared."""
    cells = {layout.target}
    if cfg.grid.open_beyond:
        from skillforge.tasks.tile.expert import thread_axis_yaw

        way = thread_axis_yaw(layout.cell_center(cfg)[:2]) + np.pi / 2 - layout.grid_yaw
        di, dj = int(np.sign(np.cos(way))), int(np.sign(np.sin(way)))
        i, j = layout.target
        cells |= {(i + di, j), (i, j + dj), (i + di, j + dj)}
    return cells


def _local(cfg: TileTaskConfig, cell: tuple[int, int]) -> np.ndarray:
    nx, ny = cfg.grid.cells
    return np.array([(cell[0] - (nx - 1) / 2) * cfg.grid.pitch, (cell[1] - (ny - 1) / 2) * cfg.grid.pitch])


def _turn(yaw: float) -> np.ndarray:
    return np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])


def sample_layout(cfg: TileTaskConfig, rng: np.random.Generator, target: tuple[int, int] | None = None) -> Layout:
    """A target cell inside the arm's reach (``context.target_distance/azimuth``), the grid around it, turned so
    that the cell's diagonal points at the robot (``context.grid_yaw`` jitter), and the tile on the cart."""
    c = cfg.context
    nx, ny = cfg.grid.cells
    if target is None:  # an inner cell, so the target has installed neighbours on every side
        target = (int(rng.integers(1, max(2, nx - 1))), int(rng.integers(1, max(2, ny - 1))))
    distance, azimuth = rng.uniform(*c.target_distance), rng.uniform(*c.target_azimuth)
    center = distance * np.array([np.cos(azimuth), np.sin(azimuth)])
    from skillforge.tasks.tile.expert import thread_axis_yaw  # the grid hangs so one diagonal lies along it

    grid_yaw = float(thread_axis_yaw(center) - np.pi / 4 + rng.uniform(-c.grid_yaw, c.grid_yaw))
    jitter = c.tile_jitter
    tile = np.array([*(np.asarray(cfg.stand.center) + rng.uniform(-jitter, jitter, 2)),
                     cfg.stand.height + cfg.tile.thickness / 2])
    return Layout(grid_offset=center - _turn(grid_yaw) @ _local(cfg, target), grid_yaw=grid_yaw, target=target,
                  tile_start=tile, tile_yaw=float(rng.uniform(-c.tile_yaw, c.tile_yaw)))


def build_world(spec: mujoco.MjSpec, cfg: TileTaskConfig) -> None:
    """Floor, deck, stand, ceiling (grid, installed tiles, slab), the tile, distractor slots and lights."""
    world = spec.worldbody
    quality = spec.visual.quality
    quality.shadowsize, quality.offsamples = 0, 0
    # Ceiling, slab and tile are matte: a specular highlight washes a face toward white, and the judge of the
    # translation tells the tile and the empty cell apart by colour (detector.py)
    spec.add_material(name=MATTE, specular=0.0, shininess=0.0, reflectance=0.0)
    world.add_geom(name="floor", type=_GEOM.mjGEOM_PLANE, size=[6, 6, 0.1], pos=[0, 0, -1.6],
                   rgba=[0.45, 0.45, 0.45, 1])
    world.add_geom(name="deck", type=_GEOM.mjGEOM_BOX, size=[0.9, 0.9, 0.05], pos=[0.2, 0.0, -0.05],
                   rgba=list(DECK_RGBA))
    world.add_geom(name="lift", type=_GEOM.mjGEOM_BOX, size=[0.5, 0.5, 0.75], pos=[0.2, 0.0, -0.85],
                   rgba=[0.3, 0.3, 0.32, 1], contype=0, conaffinity=0)
    _add_stand(world, cfg)
    _add_ceiling(world, cfg)
    _add_tile(world, cfg)
    _add_hands(world)
    for k in range(MAX_DISTRACTORS):
        body = world.add_body(name=f"{DISTRACTOR}{k}", mocap=True, pos=list(PARKED))
        shape = _GEOM.mjGEOM_BOX if k % 2 == 0 else _GEOM.mjGEOM_CYLINDER
        body.add_geom(name=f"{DISTRACTOR}{k}_geom", type=shape, size=[0.05, 0.05, 0.08], rgba=[0.2, 0.6, 0.3, 1],
                      contype=0, conaffinity=0)
    for k, pos in enumerate(([0.8, -0.8, -0.2], [-0.4, 0.6, -0.3], [0.6, 0.7, 0.1])):
        world.add_light(name=f"work_light{k}", pos=pos, dir=list(np.array([0.5, 0.0, 0.9]) - np.array(pos)),
                        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0, diffuse=[0.5, 0.5, 0.5])


def _add_stand(world: mujoco.MjsBody, cfg: TileTaskConfig) -> None:
    """A stand whose top is a U-shaped frame, open toward +y (the ceiling's side), on two posts on its side away
    from the robot (+x): the tile rests on its bars, the arm reaches up inside the U from below and leaves through
    the open side with the tile."""
    sx, sy = cfg.stand.center
    top, inner = cfg.stand.height, cfg.stand.rail_gap
    yaw = cfg.stand.yaw
    stand = world.add_body(name=STAND, pos=[sx, sy, 0.0], quat=[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    bar = 0.03  # the frame's bars: the tile's edges rest on their inner half
    half = inner / 2 + bar
    for k, (x, y, hx, hy) in enumerate(((-(inner + bar) / 2, 0, bar / 2, half),
                                         ((inner + bar) / 2, 0, bar / 2, half),
                                         (0, -(inner + bar) / 2, inner / 2, bar / 2))):
        stand.add_geom(name=f"rail{k}", type=_GEOM.mjGEOM_BOX, size=[hx, hy, 0.01], pos=[x, y, top - 0.01],
                       rgba=list(STAND_RGBA), friction=[0.8, 0.005, 0.0001])
    corner = inner / 2 + bar / 2
    for k, (x, y) in enumerate(((corner, half - 0.015), (corner, -corner))):  # posts on the far side only: the
        # robot's elbow swings under the near side
        stand.add_geom(name=f"leg{k}", type=_GEOM.mjGEOM_BOX, size=[0.015, 0.015, top / 2 - 0.01],
                       pos=[x, y, top / 2 - 0.01], rgba=list(STAND_RGBA))


def _add_ceiling(world: mujoco.MjsBody, cfg: TileTaskConfig) -> None:
    """T-bars as boxes (flange ledge, upright web) on a mocap body at the flanges' top plane (local z = 0)."""
    g = cfg.grid
    nx, ny = g.cells
    ceiling = world.add_body(name=CEILING, mocap=True, pos=[0.5, 0.0, g.height])
    half_x, half_y = nx * g.pitch / 2, ny * g.pitch / 2
    for axis, count, half_len in ((0, nx, half_y), (1, ny, half_x)):  # lines of constant x, then of constant y
        for k in range(count + 1):
            at = (k - count / 2) * g.pitch
            for part, width, height, z in (("flange", g.flange_width, g.flange_thickness, -g.flange_thickness / 2),
                                           ("web", g.web_thickness, g.web_height, g.web_height / 2)):
                size = [width / 2, half_len, height / 2] if axis == 0 else [half_len, width / 2, height / 2]
                pos = [at, 0.0, z] if axis == 0 else [0.0, at, z]
                ceiling.add_geom(name=f"tbar_{'xy'[axis]}{k}_{part}", type=_GEOM.mjGEOM_BOX, size=size, pos=pos,
                                 rgba=list(GRID_RGBA), material=MATTE, friction=[0.6, 0.005, 0.0001])
    t = cfg.tile
    for i in range(nx):
        for j in range(ny):
            center = [(i - (nx - 1) / 2) * g.pitch, (j - (ny - 1) / 2) * g.pitch, t.thickness / 2]
            ceiling.add_geom(name=f"installed_{i}_{j}", type=_GEOM.mjGEOM_BOX,
                             size=[t.size / 2, t.size / 2, t.thickness / 2], pos=center, rgba=list(INSTALLED_RGBA),
                             material=MATTE)
    ceiling.add_geom(name="slab", type=_GEOM.mjGEOM_BOX, size=[half_x + 1.0, half_y + 1.0, 0.05],
                     pos=[0.0, 0.0, g.plenum + 0.05], rgba=list(SLAB_RGBA), material=MATTE)


def _add_tile(world: mujoco.MjsBody, cfg: TileTaskConfig) -> None:
    t = cfg.tile
    body = world.add_body(name=TILE, pos=[*cfg.stand.center, cfg.stand.height + t.thickness / 2])
    body.add_freejoint(name="tile_free")
    body.add_geom(name="tile_geom", type=_GEOM.mjGEOM_BOX, size=[t.size / 2, t.size / 2, t.thickness / 2],
                  mass=t.mass, rgba=list(NEW_TILE_RGBA), material=MATTE, friction=[0.8, 0.005, 0.0001], condim=3,
                  solref=[0.005, 1], solimp=[0.95, 0.99, 0.001, 0.5, 2])


def _add_hands(world: mujoco.MjsBody) -> None:
    """The demonstrator's two hands and forearms, on one mocap body whose frame sits on the tile's underside between
    them (x along the tile's edge, z its normal): a person holding the tile up from below near its low edge. Seen,
    never touched (the demonstration moves the tile itself); parked below the floor when nobody demonstrates."""
    hands = world.add_body(name=HANDS, mocap=True, pos=list(PARKED))
    for side, x in (("left", -0.14), ("right", 0.14)):
        hands.add_geom(name=f"{side}_hand", type=_GEOM.mjGEOM_BOX, size=[0.045, 0.055, 0.016], pos=[x, 0.0, -0.017],
                       rgba=list(SKIN_RGBA), contype=0, conaffinity=0)
        hands.add_geom(name=f"{side}_forearm", type=_GEOM.mjGEOM_CAPSULE, size=[0.036, 0.0, 0.0],
                       fromto=[x, -0.04, -0.05, 1.5 * x, -0.22, -0.30], rgba=list(SLEEVE_RGBA), contype=0,
                       conaffinity=0)


class World:
    """Addresses into the compiled model, and placing one episode's layout."""

    def __init__(self, model: mujoco.MjModel, cfg: TileTaskConfig) -> None:
        self.cfg = cfg
        self.ceiling_mocap = model.body(CEILING).mocapid[0]
        self.tile_body = model.body(TILE).id
        self.tile_joint = model.joint("tile_free")
        self.tile_geom = model.geom("tile_geom").id
        nx, ny = cfg.grid.cells
        self.installed = {(i, j): model.geom(f"installed_{i}_{j}").id for i in range(nx) for j in range(ny)}
        self.installed_rgba = model.geom_rgba[list(self.installed.values())].copy()
        self.distractors = [model.body(f"{DISTRACTOR}{k}").mocapid[0] for k in range(MAX_DISTRACTORS)]
        self.distractor_geoms = [model.geom(f"{DISTRACTOR}{k}_geom").id for k in range(MAX_DISTRACTORS)]
        self.hands_mocap = model.body(HANDS).mocapid[0]

    def place(self, model: mujoco.MjModel, data: mujoco.MjData, layout: Layout, rng: np.random.Generator) -> None:
        """The grid where the layout says, its target cell empty (``empty_cells``), the tile on the stand, the
        distractors."""
        cfg = self.cfg
        data.mocap_pos[self.ceiling_mocap] = [*layout.grid_offset, cfg.grid.height]
        data.mocap_quat[self.ceiling_mocap] = [np.cos(layout.grid_yaw / 2), 0.0, 0.0, np.sin(layout.grid_yaw / 2)]
        empty_ones = empty_cells(cfg, layout)
        for k, (cell, geom) in enumerate(self.installed.items()):
            empty = cell in empty_ones
            model.geom_rgba[geom] = [0, 0, 0, 0] if empty else self.installed_rgba[k]
            model.geom_contype[geom] = model.geom_conaffinity[geom] = 0 if empty else 1
        adr = self.tile_joint.qposadr[0]
        data.qpos[adr:adr + 3] = layout.tile_start
        yaw = layout.tile_yaw
        data.qpos[adr + 3:adr + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        data.qvel[self.tile_joint.dofadr[0]:self.tile_joint.dofadr[0] + 6] = 0.0
        data.mocap_pos[self.hands_mocap] = PARKED
        count = int(rng.integers(0, min(cfg.context.distractors, MAX_DISTRACTORS) + 1))
        for k, mocap in enumerate(self.distractors):
            if k < count:  # on the deck, away from the robot's base and the stand
                angle, radius = rng.uniform(0.3 * np.pi, 1.7 * np.pi), rng.uniform(0.45, 0.8)
                data.mocap_pos[mocap] = [radius * np.cos(angle), radius * np.sin(angle), 0.08]
            else:
                data.mocap_pos[mocap] = PARKED

    def set_tile_pose(self, data: mujoco.MjData, pos: np.ndarray, rot: np.ndarray) -> None:
        """Put the tile there, at rest (a kinematic move: the demonstrator's hands carry it)."""
        adr, dof = self.tile_joint.qposadr[0], self.tile_joint.dofadr[0]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).ravel())
        data.qpos[adr:adr + 3], data.qpos[adr + 3:adr + 7] = pos, quat
        data.qvel[dof:dof + 6] = 0.0

    def tile_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The tile's centre (world) and rotation matrix (3, 3)."""
        return data.xpos[self.tile_body].copy(), data.xmat[self.tile_body].reshape(3, 3).copy()
