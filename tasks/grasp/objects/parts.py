"""Part constructors in engineering terms (a bar from here to there, a plate, an extruded outline).

Tools and procedural objects are written with these, so their code reads like a drawing: endpoints and
thicknesses in metres, not MuJoCo's half sizes and quaternions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from skillforge.tasks.grasp.objects.model import GeomPart

Vec = Sequence[float] | np.ndarray


def quat_z_to(direction: Vec) -> tuple[float, float, float, float]:
    """The shortest rotation taking the z axis onto ``direction`` (wxyz): how capsules and cylinders are aimed."""
    x, y, z = (float(c) for c in direction)
    length = math.sqrt(x * x + y * y + z * z)
    w = 1.0 + z / length
    if w < 1e-9:  # pointing down: half a turn about x
        return (0.0, 1.0, 0.0, 0.0)
    norm = math.sqrt(w * w + (x * x + y * y) / length**2)
    return (w / norm, -y / length / norm, x / length / norm, 0.0)


def yaw_quat(angle: float) -> tuple[float, float, float, float]:
    """Rotation about z by ``angle`` (rad), wxyz."""
    return (float(np.cos(angle / 2)), 0.0, 0.0, float(np.sin(angle / 2)))


def rod(start: Vec, end: Vec, radius: float, *, kind: str = "capsule", **style: Any) -> GeomPart:
    """A capsule (hemisphere centres at the ends) or cylinder (flat faces at the ends) from ``start`` to ``end``."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    return GeomPart(kind=kind, size=(radius, np.linalg.norm(b - a) / 2.0, 0.0), pos=tuple((a + b) / 2.0),
                    quat=quat_z_to(b - a), **style)


def block(center: Vec, size: Vec, *, yaw: float = 0.0, **style: Any) -> GeomPart:
    """A box of full ``size`` (x, y, z) at ``center``, turned by ``yaw`` about z."""
    return GeomPart(kind="box", size=tuple(np.asarray(size, float) / 2.0), pos=tuple(center), quat=yaw_quat(yaw),
                    **style)


def disc(center: Vec, radius: float, thickness: float, **style: Any) -> GeomPart:
    """A cylinder standing on z (a washer, a pivot, a ring seen from above) of full ``thickness``."""
    return GeomPart(kind="cylinder", size=(radius, thickness / 2.0, 0.0), pos=tuple(center), **style)


def ball(center: Vec, radius: float, **style: Any) -> GeomPart:
    """A sphere."""
    return GeomPart(kind="sphere", size=(radius, 0.0, 0.0), pos=tuple(center), **style)


def plate(outline_xy: Vec, z_low: float, z_high: float, **style: Any) -> GeomPart:
    """A convex mesh: the convex outline (k, 2) in the xy plane extruded from ``z_low`` to ``z_high``."""
    xy = np.asarray(outline_xy, float)
    verts = np.vstack([np.c_[xy, np.full(len(xy), z_low)], np.c_[xy, np.full(len(xy), z_high)]])
    return GeomPart(kind="mesh", vertices=verts, **style)


def faceted_rod(start: Vec, end: Vec, radius: float, *, sides: int = 6, end_radius: float | None = None,
                **style: Any) -> GeomPart:
    """A convex mesh prism (or frustum, with ``end_radius``) of ``sides`` faces from ``start`` to ``end``.

    One face points straight down when the axis is horizontal, so a faceted handle rests on a flat
    instead of rolling away (why screwdriver handles are hexagonal).
    """
    a, b = np.asarray(start, float), np.asarray(end, float)
    axis = (b - a) / np.linalg.norm(b - a)
    up = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    side = np.cross(axis, up)
    side /= np.linalg.norm(side)
    up = np.cross(side, axis)
    theta = -np.pi / 2 + np.pi / sides + 2 * np.pi * np.arange(sides) / sides
    ring = np.outer(np.cos(theta), side) + np.outer(np.sin(theta), up)
    verts = np.vstack([a + radius * ring, b + (radius if end_radius is None else end_radius) * ring])
    return GeomPart(kind="mesh", vertices=verts, **style)


def oval(center_xy: Vec, length: float, width: float, *, sides: int = 12) -> np.ndarray:
    """Outline (sides, 2) of an ellipse ``length`` along x and ``width`` along y: finger loops, grips."""
    theta = 2 * np.pi * np.arange(sides) / sides
    return np.c_[center_xy[0] + length / 2 * np.cos(theta), center_xy[1] + width / 2 * np.sin(theta)]
