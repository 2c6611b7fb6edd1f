"""The grasp world in MjSpec: a table, a tray on it, and object slots filled from an object set.

Objects live in slots compiled into the model once per pool. A slot not used this episode is parked
under the table with its contacts off, hidden and gravity-compensated, so changing the episode's
objects costs no recompile (a compile with 5 new meshes costs 10-14 ms, measured); only a new pool does.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from skillforge.tasks.grasp.surface import geom_surface

SLOT_PREFIX = "object"
PARKED_GROUP = 5  # a geom group the cameras do not draw (mjvOption shows groups 0-2)
_GEOM = mujoco.mjtGeom


class GraspObject(Protocol):
    """What a slot needs of an object model (``skillforge.tasks.grasp.objects.ObjectModel``)."""

    name: str
    mass: float

    def add_to_body(self, spec: mujoco.MjSpec, body: mujoco.MjsBody, *, prefix: str) -> None: ...

    @property
    def bounding_radius(self) -> float: ...

    @property
    def half_height(self) -> float: ...


@dataclass(frozen=True, kw_only=True)
class TrayGeometry:
    """Where the table and the tray are; every height the task uses is measured from ``table_top``."""

    center: tuple[float, float] = (0.58, 0.0)
    inner_size: tuple[float, float] = (0.40, 0.40)
    wall_height: float = 0.06
    wall_thickness: float = 0.01
    floor_thickness: float = 0.01
    table_top: float = 0.0

    @property
    def floor_z(self) -> float:
        """Height of the surface objects rest on."""
        return self.table_top + self.floor_thickness

    @property
    def origin(self) -> np.ndarray:
        """The tray centre on its floor: observations are relative to it."""
        return np.array([self.center[0], self.center[1], self.floor_z])


def add_table_and_tray(spec: mujoco.MjSpec, tray: TrayGeometry) -> None:
    """Floor, table (the robot stands on it at the origin), tray and lights."""
    world = spec.worldbody
    world.add_geom(name="floor", type=_GEOM.mjGEOM_PLANE, size=[4, 4, 0.1], pos=[0, 0, tray.table_top - 0.75],
                   rgba=[0.5, 0.5, 0.52, 1])
    cx, cy = tray.center
    hx, hy = tray.inner_size[0] / 2, tray.inner_size[1] / 2
    back, front = -0.3, cx + hx + 0.15  # from behind the robot's base to past the tray
    table = world.add_geom(name="table", type=_GEOM.mjGEOM_BOX,
                           size=[(front - back) / 2, max(0.6, abs(cy) + hy + 0.15), 0.375],
                           pos=[(front + back) / 2, 0.0, tray.table_top - 0.375], rgba=[0.62, 0.5, 0.38, 1],
                           friction=[0.6, 0.005, 0.0001])
    tray_body = world.add_body(name="tray", pos=[cx, cy, tray.table_top])
    t, h, f = tray.wall_thickness, tray.wall_height, tray.floor_thickness
    tray_rgba = [0.25, 0.35, 0.45, 1]
    surfaces = [table, tray_body.add_geom(name="tray_floor", type=_GEOM.mjGEOM_BOX, size=[hx + t, hy + t, f / 2],
                                          pos=[0, 0, f / 2], rgba=tray_rgba, friction=[0.7, 0.005, 0.0001])]
    for name, size, pos in (
        ("tray_wall_px", [t / 2, hy + t, h / 2], [hx + t / 2, 0, h / 2]),
        ("tray_wall_nx", [t / 2, hy + t, h / 2], [-hx - t / 2, 0, h / 2]),
        ("tray_wall_py", [hx, t / 2, h / 2], [0, hy + t / 2, h / 2]),
        ("tray_wall_ny", [hx, t / 2, h / 2], [0, -hy - t / 2, h / 2]),
    ):
        surfaces.append(tray_body.add_geom(name=name, type=_GEOM.mjGEOM_BOX, size=size, pos=pos, rgba=tray_rgba))
    for geom in surfaces:  # as stiff as the objects' and the pads' contacts: a pile must not sink into the tray
        geom.solref, geom.solimp = [0.01, 1.0], [0.95, 0.99, 0.001, 0.5, 2.0]
    world.add_light(name="key", pos=[cx, cy - 0.5, 1.8], dir=[0, 0.3, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    castshadow=False, diffuse=[0.7, 0.7, 0.7], ambient=[0.25, 0.25, 0.25])


def add_bin(spec: mujoco.MjSpec, tray: TrayGeometry, xy: tuple[float, float], half: float = 0.12,
            height: float = 0.12) -> None:
    """An open box on the table, as a place to drop objects (``place(at=bin)``)."""
    body = spec.worldbody.add_body(name="bin", pos=[xy[0], xy[1], tray.table_top])
    rgba, t = [0.3, 0.5, 0.3, 1], 0.01
    body.add_geom(name="bin_floor", type=_GEOM.mjGEOM_BOX, size=[half, half, t / 2], pos=[0, 0, t / 2], rgba=rgba)
    for name, size, pos in (("bin_wall_px", [t / 2, half, height / 2], [half, 0, height / 2]),
                            ("bin_wall_nx", [t / 2, half, height / 2], [-half, 0, height / 2]),
                            ("bin_wall_py", [half, t / 2, height / 2], [0, half, height / 2]),
                            ("bin_wall_ny", [half, t / 2, height / 2], [0, -half, height / 2])):
        body.add_geom(name=name, type=_GEOM.mjGEOM_BOX, size=size, pos=pos, rgba=rgba)


def park_position(slot: int, tray: TrayGeometry) -> np.ndarray:
    """Under the table, one place per slot: out of sight and out of the way."""
    return np.array([tray.center[0] - 0.3 + 0.12 * (slot % 6), tray.center[1] - 0.4 + 0.16 * (slot // 6),
                     tray.table_top - 0.45])


def slot_body_name(slot: int, obj: GraspObject) -> str:
    """``object<slot>_<name>``: the object's name in it, so a trace never shows one object's mesh for another."""
    return f"{SLOT_PREFIX}{slot}_" + re.sub(r"[^A-Za-z0-9_.-]", "_", obj.name)


def add_object_slot(spec: mujoco.MjSpec, slot: int, obj: GraspObject, tray: TrayGeometry) -> None:
    """A free body holding ``obj``'s geoms, starting parked."""
    body = spec.worldbody.add_body(name=slot_body_name(slot, obj), pos=list(park_position(slot, tray)))
    body.add_freejoint(name=f"{SLOT_PREFIX}{slot}/free")
    obj.add_to_body(spec, body, prefix=f"{SLOT_PREFIX}{slot}/")


class ObjectSlots:
    """Runtime handle on the compiled slots: park, activate and place objects by editing the model in place."""

    def __init__(self, model: mujoco.MjModel, objects: list[GraspObject], tray: TrayGeometry) -> None:
        self.objects = list(objects)
        self.tray = tray
        self.body_ids = np.array([model.body(slot_body_name(i, o)).id for i, o in enumerate(objects)], dtype=int)
        joints = [model.joint(f"{SLOT_PREFIX}{i}/free") for i in range(len(objects))]
        self.qpos_adr = np.array([j.qposadr[0] for j in joints], dtype=int)
        self.dof_adr = np.array([j.dofadr[0] for j in joints], dtype=int)
        self.geom_ids = [np.arange(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])
                         for b in self.body_ids]
        self._contype = [model.geom_contype[g].copy() for g in self.geom_ids]
        self._conaffinity = [model.geom_conaffinity[g].copy() for g in self.geom_ids]
        self._group = [model.geom_group[g].copy() for g in self.geom_ids]
        self._model = model
        self._part_points: dict[int, list[np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self.objects)

    def part_points(self, slot: int) -> list[np.ndarray]:
        """Surface points of each of the slot's geoms in its body frame (the expert's input), sampled once."""
        if slot not in self._part_points:
            self._part_points[slot] = [geom_surface(self._model, g) for g in self.geom_ids[slot]]
        return self._part_points[slot]

    def park(self, model: mujoco.MjModel, data: mujoco.MjData, slot: int) -> None:
        geoms = self.geom_ids[slot]
        model.geom_contype[geoms] = 0
        model.geom_conaffinity[geoms] = 0
        model.geom_group[geoms] = PARKED_GROUP
        model.body_gravcomp[self.body_ids[slot]] = 1.0
        self.place(data, slot, park_position(slot, self.tray), np.array([1.0, 0, 0, 0]))

    def activate(self, model: mujoco.MjModel, slot: int) -> None:
        geoms = self.geom_ids[slot]
        model.geom_contype[geoms] = self._contype[slot]
        model.geom_conaffinity[geoms] = self._conaffinity[slot]
        model.geom_group[geoms] = self._group[slot]
        model.body_gravcomp[self.body_ids[slot]] = 0.0

    def place(self, data: mujoco.MjData, slot: int, pos: np.ndarray, quat: np.ndarray) -> None:
        adr, dof = self.qpos_adr[slot], self.dof_adr[slot]
        data.qpos[adr:adr + 3] = pos
        data.qpos[adr + 3:adr + 7] = quat
        data.qvel[dof:dof + 6] = 0.0

    def pose(self, data: mujoco.MjData, slot: int) -> np.ndarray:
        """Position (3) and quaternion wxyz (4) of the slot's body."""
        adr = self.qpos_adr[slot]
        return data.qpos[adr:adr + 7].copy()
