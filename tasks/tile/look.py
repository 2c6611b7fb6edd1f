"""What the cameras see: where they are (placed from the target cell each episode) and the scene's colours.

Colours stay inside their bands (the detector relies on it): the new tile magenta, the installed tiles
pale, the slab behind an empty cell dark; everything else, distractors included, keeps away from magenta
(the robot is orange and grey, the demonstrator's hands skin-coloured). Randomized on the compiled model, so an episode costs no recompile.
"""

from __future__ import annotations

import colorsys

import mujoco
import numpy as np

from skillforge.scene import look_at_xyaxes
from skillforge.tasks.tile.config import TileTaskConfig
from skillforge.tasks.tile.scene import DISTRACTOR, MAX_DISTRACTORS

# view -> (camera position, look-at point, vertical field of view in degrees), in the lift's frame (the world): site
# cameras a worker sets up on the deck, a new spot each episode (views.jitter, views.aim_jitter), so the cell and
# the stand land somewhere else in the picture every time
VIEWS = {
    "iso": ((-0.75, 0.75, 0.25), (0.25, -0.3, 1.0), 65.0),
    "bottom": ((0.4, 0.1, 0.02), (0.25, -0.3, 1.1), 80.0),
    "side": ((-1.3, -0.6, 0.5), (0.25, -0.3, 0.95), 60.0),
}


def _quat(pos: np.ndarray, lookat: np.ndarray) -> np.ndarray:
    x, y = np.split(look_at_xyaxes(pos, lookat), 2)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.stack([x, y, np.cross(x, y)], axis=1).ravel())
    return quat


def view_cameras(model: mujoco.MjModel, cfg: TileTaskConfig, rng: np.random.Generator) -> None:
    """Each view's camera somewhere near its spot on the deck (``views.jitter``), aimed near its point
    (``views.aim_jitter``). The caller runs ``mj_forward`` before rendering (cameras move in ``mj_kinematics``)."""
    v = cfg.views
    for name in v.names:
        spot, aim, fovy = VIEWS[name]
        pos = np.asarray(spot) + rng.uniform(-1.0, 1.0, 3) * np.array([v.jitter, v.jitter, v.jitter / 2])
        lookat = np.asarray(aim) + rng.uniform(-v.aim_jitter, v.aim_jitter, 3)
        cam = model.camera(name).id
        model.cam_pos[cam] = pos
        model.cam_quat[cam] = _quat(pos, lookat)
        model.cam_fovy[cam] = fovy


def _hsv(h: float, s: float, v: float) -> list[float]:
    return [*colorsys.hsv_to_rgb(h % 1.0, s, v), 1.0]


class Look:
    """Per-episode colours and light, inside the bands the detector needs."""

    def __init__(self, model: mujoco.MjModel, cfg: TileTaskConfig) -> None:
        nx, ny = cfg.grid.cells
        self.installed = [model.geom(f"installed_{i}_{j}").id for i in range(nx) for j in range(ny)]
        self.grid = [g for g in range(model.ngeom) if model.geom(g).name.startswith("tbar_")]
        self.slab = model.geom("slab").id
        self.tile = model.geom("tile_geom").id
        self.deck = model.geom("deck").id
        self.stand = [g for g in range(model.ngeom) if model.geom(g).name.startswith(("rail", "leg"))]
        self.distractors = [model.geom(f"{DISTRACTOR}{k}_geom").id for k in range(MAX_DISTRACTORS)]
        self.hands = [model.geom(f"{side}_hand").id for side in ("left", "right")]
        self.sleeves = [model.geom(f"{side}_forearm").id for side in ("left", "right")]
        self.light = (model.light_dir.copy(), model.light_diffuse.copy(), model.light_ambient.copy())

    def randomize(self, model: mujoco.MjModel, rng: np.random.Generator) -> None:
        installed = _hsv(rng.uniform(0.0, 1.0), rng.uniform(0.0, 0.08), rng.uniform(0.78, 0.95))
        for g in self.installed:
            if model.geom_rgba[g, 3] > 0:  # the target cell's tile stays hidden
                model.geom_rgba[g] = installed
        grey = rng.uniform(0.55, 0.85)
        model.geom_rgba[self.grid] = [grey, grey, grey + rng.uniform(-0.03, 0.03), 1.0]
        model.geom_rgba[self.slab] = _hsv(rng.uniform(), rng.uniform(0.0, 0.3), rng.uniform(0.03, 0.12))
        model.geom_rgba[self.tile] = _hsv(rng.uniform(0.84, 0.9), rng.uniform(0.6, 0.85), rng.uniform(0.8, 1.0))
        model.geom_rgba[self.deck] = _hsv(rng.uniform(), rng.uniform(0.0, 0.25), rng.uniform(0.25, 0.5))
        model.geom_rgba[self.stand] = _hsv(rng.uniform(0.5, 0.68), rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.6))
        for g in self.distractors:  # any hue but the tile's magentas (and the robot's orange)
            model.geom_rgba[g] = _hsv(rng.uniform(0.2, 0.72), rng.uniform(0.4, 0.9), rng.uniform(0.4, 0.9))
        model.geom_rgba[self.hands] = _hsv(rng.uniform(0.03, 0.1), rng.uniform(0.25, 0.6), rng.uniform(0.35, 0.95))
        model.geom_rgba[self.sleeves] = _hsv(rng.uniform(0.0, 0.75), rng.uniform(0.1, 0.6), rng.uniform(0.3, 0.8))
        direction, diffuse, ambient = self.light
        tilt = direction + rng.uniform(-0.3, 0.3, direction.shape)
        model.light_dir[:] = tilt / np.linalg.norm(tilt, axis=1, keepdims=True)
        model.light_diffuse[:] = np.clip(diffuse * rng.uniform(0.7, 1.25), 0.0, 1.0)
        model.light_ambient[:] = np.clip(ambient + rng.uniform(0.05, 0.25), 0.0, 1.0)
