"""MuJoCo geoms as Rerun archetypes, so a trace shows the scene the policy actually saw.

Only the geometry is translated here (once per body); poses over time are the tracer's job.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from skillforge.render import VISIBLE_GROUPS  # MuJoCo hides groups 3-5 by default (usually collision duplicates)

# An infinite MuJoCo plane (size 0) is drawn with this half extent, in metres.
INFINITE_PLANE_HALF = 5.0
PLANE_HALF_THICKNESS = 1e-3
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)
_SOLID = rr.components.FillMode.Solid


@dataclass(frozen=True)
class GeomShape:
    """One drawable geom: its index inside the body, its pose in the body frame, and its shape."""

    index: int  # geom id minus the body's first geom id: stable and maps back to the model
    name: str
    pose: rr.Transform3D
    shape: Any  # a Rerun archetype (Boxes3D, Ellipsoids3D, Capsules3D, Cylinders3D, Mesh3D)


def wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    """MuJoCo stores quaternions scalar-first; Rerun wants scalar-last."""
    return np.asarray(quat)[..., [1, 2, 3, 0]]


def body_geoms(model: mujoco.MjModel, body_id: int) -> Iterator[GeomShape]:
    """The visible geoms of one body, skipping hidden groups, transparent geoms and hfields/SDFs."""
    first = int(model.body_geomadr[body_id])
    for geom_id in range(first, first + int(model.body_geomnum[body_id])):
        if model.geom_group[geom_id] >= VISIBLE_GROUPS:
            continue
        rgba = geom_rgba(model, geom_id)
        if rgba[3] <= 0.0:
            continue
        shape = _geom_shape(model, geom_id, _to_rgba8(rgba))
        if shape is None:
            continue
        pose = rr.Transform3D(
            translation=model.geom_pos[geom_id],
            quaternion=rr.Quaternion(xyzw=wxyz_to_xyzw(model.geom_quat[geom_id])),
        )
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or ""
        yield GeomShape(index=geom_id - first, name=name, pose=pose, shape=shape)


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """The colour MuJoCo renders: the material's unless the geom overrides the default grey."""
    rgba = model.geom_rgba[geom_id]
    mat_id = int(model.geom_matid[geom_id])
    if mat_id >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        return np.asarray(model.mat_rgba[mat_id])
    return np.asarray(rgba)


def _to_rgba8(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.round(np.asarray(rgba) * 255.0), 0, 255).astype(np.uint8)


def _geom_shape(model: mujoco.MjModel, geom_id: int, color: np.ndarray) -> Any | None:
    """Map one geom to an archetype centred on the geom frame (MuJoCo's convention)."""
    kind = mujoco.mjtGeom(int(model.geom_type[geom_id]))
    size = np.asarray(model.geom_size[geom_id], dtype=np.float32)
    colors = [color]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=colors, fill_mode=_SOLID)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=colors, fill_mode=_SOLID)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=colors, fill_mode=_SOLID)
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        # Rerun's capsule runs from the origin along +z; MuJoCo's is centred, half-length size[1].
        return rr.Capsules3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=colors,
            fill_mode=_SOLID,
        )
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2.0 * size[1]], radii=[size[0]], colors=colors, fill_mode=_SOLID)
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:
        half_x = size[0] if size[0] > 0 else INFINITE_PLANE_HALF
        half_y = size[1] if size[1] > 0 else INFINITE_PLANE_HALF
        return rr.Boxes3D(
            half_sizes=[[half_x, half_y, PLANE_HALF_THICKNESS]],
            centers=[[0.0, 0.0, -PLANE_HALF_THICKNESS]],  # top face at z = 0, where MuJoCo collides
            colors=colors,
            fill_mode=_SOLID,
        )
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        return _mesh(model, int(model.geom_dataid[geom_id]), color)
    return None  # hfield, sdf: not drawn


def _mesh(model: mujoco.MjModel, mesh_id: int, color: np.ndarray) -> rr.Mesh3D:
    """A compiled mesh: vertices are already in the geom frame (MuJoCo recentres them)."""
    v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    vertices = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float32)
    faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32)
    return rr.Mesh3D(
        vertex_positions=vertices,
        triangle_indices=faces,
        vertex_normals=_vertex_normals(vertices, faces),
        albedo_factor=color,
    )


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, so meshes are shaded rather than drawn flat."""
    tri = vertices[faces]
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
