"""An object to grasp: convex collision parts in one frame, a mass, a friction, and how it enters an MjSpec.

Every part is convex (a primitive or a convex vertex set) because MuJoCo collides convex shapes; a
non-convex tool is a union of parts. The frame convention all built-in objects follow: the object rests
in this frame's orientation (z up), and the origin is the centre of its axis-aligned bounding box.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import cached_property

import mujoco
import numpy as np

from skillforge.errors import SceneError

KINDS = ("box", "sphere", "capsule", "cylinder", "ellipsoid", "mesh")
_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID, "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}
_SIZES_USED = {"box": 3, "sphere": 1, "capsule": 2, "cylinder": 2, "ellipsoid": 3, "mesh": 0}
_HORIZONTAL_DIRECTIONS = np.c_[np.cos(np.arange(64) * np.pi / 32), np.sin(np.arange(64) * np.pi / 32), np.zeros(64)]
# Contact settings matching the gripper pads (robots/iiwa14): stiff, nearly rigid contacts that hold a grasp.
CONDIM = 4
SOLREF = (0.01, 1.0)
SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
# Collision hulls of user meshes are capped here: MuJoCo's convex collision cost grows with hull size.
MAX_HULL_VERTICES = 64


def quat_to_mat(quat: tuple[float, float, float, float]) -> np.ndarray:
    """Rotation matrix of a unit wxyz quaternion."""
    w, x, y, z = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def hull_volume(vertices: np.ndarray) -> float:
    """Volume of the convex hull of ``vertices`` (what MuJoCo collides and weighs for a mesh geom)."""
    from scipy.spatial import ConvexHull

    return float(ConvexHull(vertices).volume)


@dataclass(frozen=True, kw_only=True, eq=False)
class GeomPart:
    """One convex collision+visual primitive or convex mesh, placed in the object's frame.

    Example:
        >>> GeomPart(kind="capsule", size=(0.01, 0.1, 0.0))  # a 0.22 m bar along z, radius 1 cm
    """

    kind: str = field(metadata={"help": "box | sphere | capsule | cylinder | ellipsoid | mesh"})
    size: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0),
                                             metadata={"help": "MuJoCo geom size (half sizes, radius, half length)"})
    pos: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0), metadata={"help": "position in the object frame"})
    quat: tuple[float, float, float, float] = field(default=(1.0, 0.0, 0.0, 0.0), metadata={"help": "wxyz"})
    vertices: np.ndarray | None = field(default=None, metadata={"help": "(n, 3) convex vertex set, kind mesh only"})
    rgba: tuple[float, float, float, float] = field(default=(0.6, 0.6, 0.62, 1.0), metadata={"help": "colour"})
    relative_density: float = field(default=1.0, metadata={"help": "mass share ∝ this × volume (steel head, wooden "
                                                                    "handle); kg/m³ by convention, only ratios count"})

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SceneError(f"geom part kind {self.kind!r} is not one of {', '.join(KINDS)}")
        norm = math.sqrt(sum(float(q) ** 2 for q in self.quat))
        object.__setattr__(self, "quat", tuple(float(q) / norm for q in self.quat))
        object.__setattr__(self, "size", tuple(float(s) for s in self.size))
        object.__setattr__(self, "pos", tuple(float(p) for p in self.pos))
        if self.kind == "mesh":
            verts = np.array(self.vertices, dtype=float) if self.vertices is not None else np.zeros((0, 3))
            if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) < 4:
                raise SceneError(f"mesh part needs an (n>=4, 3) vertex array, got shape {verts.shape}")
            verts.flags.writeable = False
            object.__setattr__(self, "vertices", verts)
        elif self.vertices is not None:
            raise SceneError(f"a {self.kind} part takes no vertices; use kind='mesh'")
        used = _SIZES_USED[self.kind]
        if any(not v > 0 for v in self.size[:used]):
            raise SceneError(f"a {self.kind} part needs {used} positive size values, got {self.size}")
        if self.relative_density <= 0:
            raise SceneError(f"relative_density must be positive, got {self.relative_density}")

    def _key(self) -> tuple:
        verts = b"" if self.vertices is None else self.vertices.tobytes()
        return (self.kind, self.size, self.pos, self.quat, verts, self.rgba, self.relative_density)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GeomPart) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @cached_property
    def rotation(self) -> np.ndarray:
        """Part-to-object rotation matrix."""
        return quat_to_mat(self.quat)

    @cached_property
    def volume(self) -> float:
        """Solid volume (m³), the way MuJoCo computes it for this geom."""
        a, b, c = self.size
        if self.kind == "box":
            return 8.0 * a * b * c
        if self.kind == "sphere":
            return 4.0 / 3.0 * np.pi * a**3
        if self.kind == "capsule":
            return np.pi * a * a * 2.0 * b + 4.0 / 3.0 * np.pi * a**3
        if self.kind == "cylinder":
            return np.pi * a * a * 2.0 * b
        if self.kind == "ellipsoid":
            return 4.0 / 3.0 * np.pi * a * b * c
        return hull_volume(self.vertices)

    def support(self, direction: np.ndarray) -> float:
        """How far the part reaches along ``direction`` (object frame): max of p·d over the part.

        Widths follow from it: the part's width across unit ``d`` is ``support(d) + support(-d)``.
        """
        return float(self.supports(np.asarray(direction, float)[None])[0])

    def supports(self, directions: np.ndarray) -> np.ndarray:
        """``support`` for each row of an (n, 3) array of directions, in one go."""
        u = directions @ self.rotation  # each direction in the part frame
        a, b, c = self.size
        if self.kind == "box":
            reach = np.abs(u) @ np.array([a, b, c])
        elif self.kind == "sphere":
            reach = a * np.linalg.norm(u, axis=1)
        elif self.kind == "capsule":
            reach = b * np.abs(u[:, 2]) + a * np.linalg.norm(u, axis=1)
        elif self.kind == "cylinder":
            reach = b * np.abs(u[:, 2]) + a * np.hypot(u[:, 0], u[:, 1])
        elif self.kind == "ellipsoid":
            reach = np.linalg.norm(u * np.array([a, b, c]), axis=1)
        else:
            reach = np.max(u @ self.vertices.T, axis=1)
        return directions @ np.asarray(self.pos) + reach

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (low, high corners) of the part in the object frame, computed in one go."""
        pos = np.asarray(self.pos)
        rot = self.rotation
        if self.kind == "mesh":
            points = pos + self.vertices @ rot.T
            return points.min(axis=0), points.max(axis=0)
        a, b, c = self.size
        if self.kind == "box":
            reach = np.abs(rot) @ np.array([a, b, c])
        elif self.kind == "sphere":
            reach = np.full(3, a)
        elif self.kind == "ellipsoid":
            reach = np.sqrt(rot**2 @ np.array([a * a, b * b, c * c]))
        else:
            axis = np.abs(rot[:, 2])
            reach = b * axis + (a if self.kind == "capsule" else a * np.sqrt(np.clip(1 - axis**2, 0, 1)))
        return pos - reach, pos + reach

    def horizontal_radius(self) -> float:
        """Largest distance of the part from the object's z axis, at most 0.12% over.

        The farthest point lies within half a sample step of one of 64 horizontal directions, so the
        largest support over them, divided by cos(π/64), cannot fall short; exact support makes it tight.
        """
        return float(np.max(self.supports(_HORIZONTAL_DIRECTIONS)) / np.cos(np.pi / 64))

    def moved(self, offset: np.ndarray) -> GeomPart:
        """The same part translated by ``offset``."""
        return _replace(self, pos=tuple(np.asarray(self.pos) + offset))

    def scaled(self, factor: float) -> GeomPart:
        """The part scaled uniformly about the object origin."""
        verts = None if self.vertices is None else self.vertices * factor
        return _replace(self, pos=tuple(np.asarray(self.pos) * factor), size=tuple(np.asarray(self.size) * factor),
                        vertices=verts)


def _replace(part: GeomPart, **changes: object) -> GeomPart:
    fields = {"kind": part.kind, "size": part.size, "pos": part.pos, "quat": part.quat, "vertices": part.vertices,
              "rgba": part.rgba, "relative_density": part.relative_density}
    fields.update(changes)
    return GeomPart(**fields)  # type: ignore[arg-type]


def parts_bounds(parts: tuple[GeomPart, ...] | list[GeomPart]) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (low, high corners) of a union of parts, in the object frame."""
    lows, highs = zip(*(p.bounds for p in parts))
    return np.min(lows, axis=0), np.max(highs, axis=0)


def centered(parts: list[GeomPart] | tuple[GeomPart, ...]) -> tuple[GeomPart, ...]:
    """The parts shifted so the centre of their bounding box is the origin (the convention of this package)."""
    low, high = parts_bounds(parts)
    offset = -(low + high) / 2.0
    return tuple(p.moved(offset) for p in parts)


@dataclass(frozen=True, kw_only=True)
class ObjectModel:
    """A graspable object: parts in its resting frame (z up, origin at the bounding-box centre), mass, friction.

    Example:
        >>> obj = load_object_set("tools").get("hammer")
        >>> obj.add_to_body(spec, spec.worldbody.add_body(name="hammer"), prefix="hammer/")
    """

    name: str = field(metadata={"help": "unique within its set, e.g. 'hammer', 'random_0042'"})
    category: str = field(metadata={"help": "shape category, e.g. 'rod', 'drill'; 'random' for procedural objects"})
    parts: tuple[GeomPart, ...] = field(metadata={"help": "convex collision+visual parts in the object frame"})
    mass: float = field(metadata={"help": "total mass (kg)"})
    friction: tuple[float, float, float] = field(default=(0.8, 0.005, 0.0001),
                                                 metadata={"help": "sliding, torsional, rolling (MuJoCo friction)"})
    description: str = field(default="", metadata={"help": "what it is and where its dimensions and mass come from"})

    def __post_init__(self) -> None:
        if not self.parts:
            raise SceneError(f"object {self.name!r} has no parts")
        if not self.mass > 0:
            raise SceneError(f"object {self.name!r} needs a positive mass, got {self.mass}")
        object.__setattr__(self, "parts", tuple(self.parts))
        object.__setattr__(self, "friction", tuple(float(f) for f in self.friction))

    @cached_property
    def part_masses(self) -> np.ndarray:
        """Mass of each part: ``mass`` shared by relative density × volume (overlaps count twice, as in MuJoCo)."""
        weights = np.array([p.relative_density * p.volume for p in self.parts])
        return self.mass * weights / weights.sum()

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (low, high corners) in the object frame."""
        return parts_bounds(self.parts)

    @property
    def half_extents(self) -> np.ndarray:
        """Half sizes of the axis-aligned bounding box (x, y, z), resting pose; for placing by footprint."""
        low, high = self.bounds
        return (high - low) / 2.0

    @property
    def half_height(self) -> float:
        """z half extent in the resting pose: drop the origin at floor height + this (+ a clearance)."""
        return float(self.half_extents[2])

    @cached_property
    def bounding_radius(self) -> float:
        """Radius around the object's z axis that contains it in every yaw (at most 0.12% over the exact one)."""
        return max(p.horizontal_radius() for p in self.parts)

    @property
    def volume(self) -> float:
        """Sum of part volumes (m³)."""
        return float(sum(p.volume for p in self.parts))

    def fingerprint(self) -> str:
        """A hash of the shape alone (kinds, sizes, poses, vertices to 0.1 mm): equal shapes, equal prints."""
        digest = hashlib.sha1()
        for p in self.parts:
            numbers = np.concatenate([p.size, p.pos, p.quat, [] if p.vertices is None else p.vertices.ravel()])
            digest.update(p.kind.encode())
            digest.update(np.round(numbers, 4).tobytes())
        return digest.hexdigest()[:16]

    def add_to_body(self, spec: mujoco.MjSpec, body: mujoco.MjsBody, *, prefix: str) -> None:
        """Add this object's meshes (as ``prefix``-named assets) and geoms to ``body``.

        Each geom gets an explicit mass, so the body's mass is exactly ``mass`` whatever MuJoCo's own
        volume computation; contacts use condim 4 and the pads' solref/solimp so grasps hold. Give the
        body its free joint yourself. Names: ``{prefix}geom{i}``, ``{prefix}mesh{i}``.
        """
        for i, (part, part_mass) in enumerate(zip(self.parts, self.part_masses)):
            geom = body.add_geom(name=f"{prefix}geom{i}", type=_GEOM_TYPES[part.kind], size=part.size,
                                 pos=part.pos, quat=part.quat, rgba=part.rgba, mass=float(part_mass))
            if part.kind == "mesh":
                mesh_name = f"{prefix}mesh{i}"
                if spec.mesh(mesh_name) is not None:
                    raise SceneError(f"mesh asset {mesh_name!r} already exists; add {self.name!r} with another prefix")
                mesh = spec.add_mesh(name=mesh_name, uservert=part.vertices.ravel())
                if len(part.vertices) > MAX_HULL_VERTICES:
                    mesh.maxhullvert = MAX_HULL_VERTICES
                geom.meshname = mesh_name
            geom.condim = CONDIM
            geom.friction = self.friction
            geom.solref = SOLREF
            geom.solimp = SOLIMP
