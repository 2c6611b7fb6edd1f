"""The tray cameras: poses around the tray, runtime randomization, and a renderer that survives recompiles.

``mujoco.Renderer`` creates a GL context per instance (21-48 ms measured on llvmpipe); a new object
pool means a new model, so this keeps one GL context for the env's life and rebuilds only the
``MjrContext`` (~4 ms) when the model changes.
"""

from __future__ import annotations

import mujoco
import numpy as np

from skillforge.errors import ConfigError
from skillforge.scene import CameraConfig, look_at_xyaxes


def camera_rigs(*, count: int, lookat: np.ndarray, azimuth: float, elevation: float, distance: float,
                fovy: float, size: int) -> list[CameraConfig]:
    """``count`` cameras looking at ``lookat`` from evenly spread azimuths (degrees)."""
    rigs = []
    for k in range(count):
        az = np.radians(azimuth + 360.0 * k / count)
        el = np.radians(elevation)
        offset = distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        rigs.append(CameraConfig(name=f"tray_cam{k}", pos=tuple(lookat + offset), lookat=tuple(lookat),
                                 fovy=fovy, width=size, height=size))
    return rigs


WRIST_CAMERA = "wrist_cam"


def add_wrist_camera(spec: mujoco.MjSpec, tool_site: str, back: float, fovy: float) -> None:
    """A camera on the body carrying ``tool_site``, ``back`` behind it on the approach axis (the site's +z),
    looking along that axis with its image x along the site's x: it moves and turns with the jaw."""
    site = spec.site(tool_site)
    if site is None:
        raise ConfigError(f"task.cameras.wrist: the robot has no site '{tool_site}' to mount the wrist camera on")
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(site.quat, float))
    rot = rot.reshape(3, 3)
    x, y, z = rot[:, 0], rot[:, 1], rot[:, 2]
    site.parent.add_camera(name=WRIST_CAMERA, pos=list(np.asarray(site.pos) - back * z),
                           xyaxes=[*x, *(-y)], fovy=fovy)  # a camera looks along its -z: here the site's +z


def look_at_quat(pos: np.ndarray, lookat: np.ndarray) -> np.ndarray:
    """The camera quaternion (wxyz) MuJoCo derives from ``look_at_xyaxes``."""
    x, y = np.split(look_at_xyaxes(pos, lookat), 2)
    mat = np.stack([x, y, np.cross(x, y)], axis=1)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, mat.ravel())
    return quat


class SceneLook:
    """Per-episode randomization of what the cameras see, done on the compiled model (no recompile)."""

    def __init__(self, model: mujoco.MjModel, rigs: list[CameraConfig], jitter: float,
                 recolour_geoms: np.ndarray) -> None:
        self.cam_ids = np.array([model.camera(r.name).id for r in rigs], dtype=int)
        self.rigs = rigs
        self.jitter = jitter
        self.recolour_geoms = recolour_geoms
        self.rgba = model.geom_rgba[recolour_geoms].copy()
        self.light = (model.light_dir.copy(), model.light_diffuse.copy(), model.light_ambient.copy())

    def randomize(self, model: mujoco.MjModel, rng: np.random.Generator) -> None:
        for cam_id, rig in zip(self.cam_ids, self.rigs):
            pos = np.asarray(rig.pos) + rng.uniform(-self.jitter, self.jitter, 3)
            lookat = np.asarray(rig.lookat) + rng.uniform(-self.jitter, self.jitter, 3)
            model.cam_pos[cam_id] = pos
            model.cam_quat[cam_id] = look_at_quat(pos, lookat)
            model.cam_fovy[cam_id] = rig.fovy * rng.uniform(0.93, 1.07)
        direction, diffuse, ambient = self.light
        tilt = direction + rng.uniform(-0.4, 0.4, direction.shape)
        model.light_dir[:] = tilt / np.linalg.norm(tilt, axis=1, keepdims=True)
        model.light_diffuse[:] = np.clip(diffuse * rng.uniform(0.6, 1.3), 0.0, 1.0)
        model.light_ambient[:] = np.clip(ambient * rng.uniform(0.5, 1.5), 0.0, 1.0)
        shift = rng.uniform(-0.2, 0.2, (len(self.recolour_geoms), 3))
        model.geom_rgba[self.recolour_geoms, :3] = np.clip(self.rgba[:, :3] + shift, 0.0, 1.0)


class TrayRenderer:
    """Renders the task cameras into one (S, S, 3 * cameras) uint8 array."""

    def __init__(self, size: int, camera_names: list[str]) -> None:
        self.size = size
        self.camera_names = list(camera_names)
        self._gl = mujoco.GLContext(size, size)
        self._gl.make_current()
        self._context: mujoco.MjrContext | None = None
        self._scene: mujoco.MjvScene | None = None
        self._model: mujoco.MjModel | None = None
        self._option = mujoco.MjvOption()  # geom groups 0-2 drawn: parked objects (group 5) are not
        self._rect = mujoco.MjrRect(0, 0, size, size)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam_ids: list[int] = []

    def bind(self, model: mujoco.MjModel) -> None:
        """Use ``model`` from now on (a new pool was compiled)."""
        self._gl.make_current()
        if self._context is not None:
            self._context.free()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=max(200, 2 * model.ngeom))
        self._model = model
        self._cam_ids = [model.camera(name).id for name in self.camera_names]

    def render(self, data: mujoco.MjData) -> np.ndarray:
        assert self._model is not None and self._context is not None and self._scene is not None
        self._gl.make_current()
        out = np.empty((self.size, self.size, 3 * len(self._cam_ids)), dtype=np.uint8)
        frame = np.empty((self.size, self.size, 3), dtype=np.uint8)
        for k, cam_id in enumerate(self._cam_ids):
            self._camera.fixedcamid = cam_id
            mujoco.mjv_updateScene(self._model, data, self._option, None, self._camera,
                                   mujoco.mjtCatBit.mjCAT_ALL, self._scene)
            mujoco.mjr_render(self._rect, self._scene, self._context)
            mujoco.mjr_readPixels(frame, None, self._rect, self._context)
            out[:, :, 3 * k:3 * k + 3] = frame[::-1]  # OpenGL rows start at the bottom
        return out

    def close(self) -> None:
        if self._context is not None:
            self._gl.make_current()
            self._context.free()
            self._context = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None  # type: ignore[assignment]
