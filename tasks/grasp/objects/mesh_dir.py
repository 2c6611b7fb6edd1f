"""A user's own tools from a folder: one object per OBJ, STL or MJCF file, named after the file stem.

MuJoCo collides meshes as their convex hulls, so a non-convex mesh is split into convex parts with
CoACD (fixed seed, coarse settings) once; the parts are cached under ``~/.cache/skillforge/coacd/<hash>``
(``$XDG_CACHE_HOME`` respected), keyed by the file's bytes and the settings, never in the user's folder.
Optional files next to the models: ``categories.json`` ({"name": "category"}) and a sidecar
``<stem>.json`` with any of {"mass": kg, "friction": μ, "category": str}.

MJCF files: the geoms of the first body under the worldbody are taken (in that body's frame, as
compiled); mesh geoms in them are used as their convex hulls, as MuJoCo collides them, not decomposed.
The file's own mass (an ``<inertial>``, a geom ``mass`` or ``density``) is kept; else ``density`` weighs it.
Every object is recentred on its bounding box and keeps the file's orientation as its resting pose.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from skillforge.errors import SceneError
from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel, centered, hull_volume, parts_bounds

MESH_SUFFIXES = (".obj", ".stl")
MJCF_SUFFIXES = (".xml",)
SIDECAR_KEYS = ("mass", "friction", "category")
DEFAULT_FRICTION = 0.8
CONVEX_VOLUME_RATIO = 0.98  # volume / hull volume above this counts as convex
SIZE_LIMITS = (0.005, 2.0)  # largest extent (m) a graspable object can have: outside, the units are wrong
# Coarse on purpose: a grasp needs the outline, not the detail, and the first load should take seconds.
COACD_SETTINGS = {"threshold": 0.08, "max_convex_hull": 16, "preprocess_mode": "auto", "preprocess_resolution": 30,
                  "resolution": 1000, "mcts_nodes": 15, "mcts_iterations": 60, "mcts_max_depth": 2,
                  "max_ch_vertex": 64, "seed": 0}
_GEOM_KINDS = {2: "sphere", 3: "capsule", 4: "ellipsoid", 5: "cylinder", 6: "box", 7: "mesh"}  # mjtGeom values


def load_mesh_dir(folder: str | Path, *, mesh_scale: float = 1.0, density: float = 600.0) -> list[ObjectModel]:
    """Every model file in ``folder`` as an object, sorted by name; any bad file raises a one-line SceneError."""
    root = Path(folder).expanduser()
    if not root.is_dir():
        raise SceneError(f"object folder {root} does not exist; pass dir:PATH with a folder of .obj/.stl/.xml files")
    files = sorted(p for p in root.iterdir() if p.is_file() and not p.name.startswith("."))
    models = [p for p in files if p.suffix.lower() in MESH_SUFFIXES + MJCF_SUFFIXES]
    for path in files:
        if path.suffix.lower() not in MESH_SUFFIXES + MJCF_SUFFIXES + (".json",):
            raise SceneError(f"{path} has an unknown extension; object folders hold .obj, .stl or .xml files "
                             "(and optional .json sidecars): move or rename it")
    if not models:
        raise SceneError(f"object folder {root} holds no .obj, .stl or .xml files; add one model file per object")
    stems = [p.stem for p in models]
    if len(set(stems)) != len(stems):
        twice = sorted({s for s in stems if stems.count(s) > 1})
        raise SceneError(f"object folder {root} has two files named {twice[0]!r}; object names must be unique")
    categories = _read_json(root / "categories.json") if (root / "categories.json").exists() else {}
    for path in files:
        if path.suffix.lower() == ".json" and path.name != "categories.json" and path.stem not in stems:
            raise SceneError(f"sidecar {path} has no model file {path.stem}.obj/.stl/.xml; rename or remove it")
    return [_load_one(path, categories, mesh_scale, density) for path in models]


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise SceneError(f"{path} is not valid JSON ({exc}); fix or remove it") from exc
    if not isinstance(data, dict):
        raise SceneError(f"{path} must hold a JSON object, e.g. {{\"mass\": 0.5}}")
    return data


def _load_one(path: Path, categories: dict, mesh_scale: float, density: float) -> ObjectModel:
    sidecar_path = path.with_suffix(".json")
    sidecar = _read_json(sidecar_path) if sidecar_path.exists() else {}
    unknown = sorted(set(sidecar) - set(SIDECAR_KEYS))
    if unknown:
        raise SceneError(f"{sidecar_path} has unknown key {unknown[0]!r}; valid keys: {', '.join(SIDECAR_KEYS)}")
    if path.suffix.lower() in MJCF_SUFFIXES:
        parts, file_mass, file_friction = _mjcf_parts(path, mesh_scale)
        volume = sum(p.volume for p in parts)
    else:
        parts, volume = _mesh_parts(path, mesh_scale)
        file_mass, file_friction = None, DEFAULT_FRICTION
    extent = max(hi - lo for lo, hi in zip(*parts_bounds(parts)))
    if not SIZE_LIMITS[0] <= extent <= SIZE_LIMITS[1]:
        raise SceneError(f"{path} is {extent:.4g} m across after mesh_scale={mesh_scale}; objects must be "
                         f"{SIZE_LIMITS[0]}-{SIZE_LIMITS[1]} m: set mesh_scale (0.001 for a file in millimetres)")
    mass = sidecar.get("mass", file_mass if file_mass is not None else density * volume)
    if not (isinstance(mass, (int, float)) and mass > 0):
        raise SceneError(f"{path} gets mass {mass!r}; give a positive \"mass\" in {sidecar_path.name}")
    friction = float(sidecar.get("friction", file_friction))
    category = str(sidecar.get("category", categories.get(path.stem, path.stem)))
    return ObjectModel(name=path.stem, category=category, parts=centered(parts), mass=float(mass),
                       friction=(friction, 0.005, 0.0001), description=f"from {path}")


def _mesh_parts(path: Path, mesh_scale: float) -> tuple[list[GeomPart], float]:
    """Convex parts of a mesh file (itself if convex, else CoACD's) and the solid volume (m³) it weighs."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except ImportError as exc:  # trimesh reaches for a text-encoding detector on bytes that are not UTF-8
        raise SceneError(f"{path} does not load as a mesh: it is neither a binary mesh trimesh reads nor UTF-8 "
                         "text; re-export it as a triangle mesh (.obj, .stl, .ply)") from exc
    except Exception as exc:
        raise SceneError(f"{path} does not load as a mesh ({str(exc).splitlines()[0] if str(exc) else exc!r}); "
                         "re-export it as a triangle mesh") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) < 4:
        raise SceneError(f"{path} holds no triangles; re-export it as a closed triangle mesh")
    extents = np.ptp(np.asarray(mesh.vertices), axis=0)
    try:
        with np.errstate(all="ignore"):  # trimesh divides by a flat mesh's zero volume
            hull = mesh.convex_hull
    except Exception:  # noqa: BLE001 - any failure means no usable hull, reported below
        hull = None
    if hull is None or extents.min() <= 1e-3 * extents.max() or not hull.volume > 0:
        raise SceneError(f"{path} is flat or degenerate (no 3-D volume); export a solid mesh")
    watertight = bool(mesh.is_watertight) and abs(mesh.volume) > 0
    if watertight and abs(mesh.volume) / hull.volume > CONVEX_VOLUME_RATIO:
        pieces, volume = [np.asarray(hull.vertices)], float(hull.volume)
    else:  # CoACD also repairs open meshes; their volume is then that of the parts
        pieces = _decompose(path, mesh)
        volume = abs(float(mesh.volume)) if watertight else sum(hull_volume(v) for v in pieces)
    parts = [GeomPart(kind="mesh", vertices=verts * mesh_scale) for verts in pieces]
    return parts, volume * mesh_scale**3


def cache_dir() -> Path:
    """Where CoACD results live: ``$XDG_CACHE_HOME/skillforge/coacd`` or ``~/.cache/skillforge/coacd``."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "skillforge" / "coacd"


def _decompose(path: Path, mesh: object) -> list[np.ndarray]:
    """CoACD's convex parts of a non-convex mesh, from the disk cache when this file was seen before."""
    key = hashlib.sha256(path.read_bytes() + json.dumps(COACD_SETTINGS, sort_keys=True).encode()).hexdigest()[:24]
    cached = cache_dir() / key / "parts.npz"
    if cached.exists():
        with np.load(cached) as data:
            return [data[k] for k in sorted(data.files, key=lambda k: int(k[1:]))]
    import coacd

    coacd.set_log_level("error")
    result = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), **COACD_SETTINGS)
    pieces = [np.asarray(verts, float) for verts, _faces in result if len(verts) >= 4]
    if not pieces:
        raise SceneError(f"{path}: convex decomposition returned nothing; check the mesh is a closed solid")
    cached.parent.mkdir(parents=True, exist_ok=True)
    partial = cached.with_name(f"parts.{os.getpid()}.tmp.npz")  # write then rename: parallel loads never see half
    np.savez(partial, **{f"p{i}": v for i, v in enumerate(pieces)})
    os.replace(partial, cached)
    return pieces


def _mjcf_parts(path: Path, mesh_scale: float) -> tuple[list[GeomPart], float | None, float]:
    """The geoms of the file's first body (body frame), its mass if the file sets one, its first geom's friction.

    A file sets a mass with an ``<inertial>``, a geom ``mass`` or a non-default geom ``density``; that mass
    is kept as is (mesh_scale does not change it). Otherwise the caller weighs the parts by ``density``.
    """
    import mujoco

    try:
        spec = mujoco.MjSpec.from_file(str(path))
        model = spec.compile()
    except Exception as exc:
        raise SceneError(f"{path} does not compile as MJCF ({str(exc).splitlines()[0]}); fix the file") from exc
    bodies = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    geoms = [g for g in range(model.ngeom) if bodies and model.geom_bodyid[g] == bodies[0]]
    if not geoms:
        raise SceneError(f"{path} has no body with geoms under its worldbody; put the object's geoms in one body")
    parts = []
    for g in geoms:
        kind = _GEOM_KINDS.get(int(model.geom_type[g]))
        if kind is None:
            raise SceneError(f"{path}: geom {g} has a type (planes, height fields, SDFs) an object cannot use")
        verts = None
        if kind == "mesh":
            mesh_id = model.geom_dataid[g]
            start, count = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
            verts = model.mesh_vert[start:start + count].astype(float) * mesh_scale
        size = (0.0, 0.0, 0.0) if kind == "mesh" else tuple(model.geom_size[g] * mesh_scale)
        parts.append(GeomPart(kind=kind, size=size, pos=tuple(model.geom_pos[g] * mesh_scale),
                              quat=tuple(model.geom_quat[g]), vertices=verts, rgba=tuple(model.geom_rgba[g])))
    first = spec.worldbody.first_body()
    sets_mass = first.explicitinertial or any(not np.isnan(g.mass) or g.density != 1000.0 for g in first.geoms)
    mass = float(model.body_mass[bodies[0]]) if sets_mass else None
    return parts, mass, float(model.geom_friction[geoms[0]][0])
