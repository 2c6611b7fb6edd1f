"""Points on the surface of compiled geoms, in their body's frame: what the scripted expert reasons over.

Sampled about every 6 mm (capped per edge); on a mesh, a grid on every face of at most 12 steps along its longest
edge (2 cm apart on a 25 cm band), so a long thin face has points all along it and the expert sees it under a finger.
"""

from __future__ import annotations

import mujoco
import numpy as np

_G = mujoco.mjtGeom
SPACING = 0.006  # m
_MAX_PER_EDGE = 30


def _count(length: float) -> int:
    return int(np.clip(np.ceil(length / SPACING) + 1, 2, _MAX_PER_EDGE))


def _ring(radius: float, n: int = 12) -> np.ndarray:
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(n)], axis=1)


def _box(half: np.ndarray) -> np.ndarray:
    axes = [np.linspace(-h, h, _count(2 * h)) for h in half]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    on_face = np.any(np.isclose(np.abs(grid), half, rtol=0, atol=1e-12), axis=1)
    return grid[on_face]


def _tube(radius: float, half: float, caps: str) -> np.ndarray:
    """Rings along z; ``caps`` 'flat' (cylinder) adds end discs, 'round' (capsule) hemispheres."""
    rings = [_ring(radius) + [0, 0, z] for z in np.linspace(-half, half, _count(2 * half))]
    for sign in (-1, 1):
        if caps == "flat":
            rings += [_ring(radius * 0.5, 8) + [0, 0, sign * half], np.array([[0, 0, sign * half]])]
        else:
            for angle in (np.pi / 6, np.pi / 3):
                rings.append(_ring(radius * np.cos(angle), 10) + [0, 0, sign * (half + radius * np.sin(angle))])
            rings.append(np.array([[0, 0, sign * (half + radius)]]))
    return np.concatenate(rings)


def _ellipsoid(radii: np.ndarray) -> np.ndarray:
    rows = [np.array([[0, 0, -1.0], [0, 0, 1.0]])]
    for lat in np.linspace(-np.pi / 2, np.pi / 2, 9)[1:-1]:
        rows.append(_ring(np.cos(lat), 16) + [0, 0, np.sin(lat)])
    return np.concatenate(rows) * radii


_MAX_PER_FACE_EDGE = 12  # a triangle's grid steps along its longest edge


def _mesh(model: mujoco.MjModel, mesh: int) -> np.ndarray:
    """The vertices and a barycentric grid on every face: SPACING apart, or 12 steps on a face longer than that."""
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    verts = model.mesh_vert[start:start + count].astype(float)
    fstart, fcount = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    tris = verts[model.mesh_face[fstart:fstart + fcount]]  # (n, 3, 3)
    points = [verts, tris.mean(axis=1)]
    longest = np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2).max(axis=1)
    steps = np.clip(np.ceil(longest / SPACING), 1, _MAX_PER_FACE_EDGE).astype(int)
    for k in np.unique(steps):
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        weights = np.stack([i[keep], j[keep], k - i[keep] - j[keep]], axis=1) / k  # (m, 3) barycentric
        points.append(np.einsum("mv,fvc->fmc", weights, tris[steps == k]).reshape(-1, 3))
    return np.concatenate(points)


def geom_surface(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """Surface points (n, 3) of ``geom`` in its body's frame."""
    kind = int(model.geom_type[geom])  # compare as ints: an mjtGeom never equals an np.int32 inside `in`
    size = model.geom_size[geom]
    if kind == int(_G.mjGEOM_MESH):
        local = _mesh(model, model.geom_dataid[geom])
    elif kind == int(_G.mjGEOM_BOX):
        local = _box(size)
    elif kind == int(_G.mjGEOM_CYLINDER):
        local = _tube(size[0], size[1], "flat")
    elif kind == int(_G.mjGEOM_CAPSULE):
        local = _tube(size[0], size[1], "round")
    elif kind == int(_G.mjGEOM_ELLIPSOID):
        local = _ellipsoid(size[:3])
    else:  # sphere, and a bounding sphere for anything else
        local = _ellipsoid(np.full(3, size[0] if kind == int(_G.mjGEOM_SPHERE) else model.geom_rbound[geom]))
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[geom])
    return local @ rot.reshape(3, 3).T + model.geom_pos[geom]
