"""Headless offscreen rendering of a scene's cameras (EGL on machines without a display)."""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import gl_context

from skillforge.errors import SceneError

VISIBLE_GROUPS = 3  # MjvOption's default geomgroup draws groups 0-2


class CameraRenderer:
    """Renders named cameras of one model; one ``mujoco.Renderer`` per image size, reused."""

    def __init__(self, model: mujoco.MjModel, sizes: dict[str, tuple[int, int]]) -> None:
        self._model = model
        self._sizes = dict(sizes)  # camera name -> (height, width)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._fronts: dict[str, FrontPass] = {}
        for name in self._sizes:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name) < 0:
                raise SceneError(f"camera '{name}' is not in the scene; add it with SceneBuilder.add_camera")

    @property
    def cameras(self) -> tuple[str, ...]:
        return tuple(self._sizes)

    def _renderer(self, size: tuple[int, int]) -> mujoco.Renderer:
        if size not in self._renderers:
            self._renderers[size] = mujoco.Renderer(self._model, height=size[0], width=size[1])
        return self._renderers[size]

    def render(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """An HxWx3 uint8 RGB image of ``camera``."""
        renderer = self._renderer(self._sizes[camera])
        renderer.update_scene(data, camera=camera)
        return renderer.render().copy()

    def render_geoms(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """An HxW int array of ``camera``'s view with the id of the geom each pixel shows (-1: none)."""
        renderer = self._renderer(self._sizes[camera])
        renderer.update_scene(data, camera=camera)
        renderer.enable_segmentation_rendering()
        try:
            ids, types = np.moveaxis(renderer.render(), -1, 0)
        finally:
            renderer.disable_segmentation_rendering()
        # int(): against the enum itself numpy compares pixel by pixel in Python (3.5 ms a 48 x 48 frame)
        return np.where(types == int(mujoco.mjtObj.mjOBJ_GEOM), ids, -1)

    def render_with_group(self, data: mujoco.MjData, camera: str, group: int) -> tuple[np.ndarray, np.ndarray]:
        """``camera``'s HxWx3 colour frame (as :meth:`render` draws it) and an HxW bool mask of the pixels where a
        geom of visual ``group`` is the one seen. The same mask as the ids of :meth:`render_geoms` in that group (to the
        pixel), at about half their cost: a depth pass of the group's geoms alone against the colour pass's depth."""
        if not 0 <= group < VISIBLE_GROUPS:
            raise SceneError(f"geom group {group} is not drawn by default; use a group in 0-{VISIBLE_GROUPS - 1}")
        front = self.front_pass(camera)
        return front.colour(data), front.shown(data, group)

    def front_pass(self, camera: str) -> FrontPass:
        """The :class:`FrontPass` of ``camera`` (made on first use)."""
        if camera not in self._fronts:
            self._fronts[camera] = FrontPass(self._model, camera, self._sizes[camera])
        return self._fronts[camera]

    def render_all(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        return {name: self.render(data, name) for name in self._sizes}

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        for front in self._fronts.values():
            front.close()
        self._fronts.clear()


class FrontPass:
    """One camera's colour frame with its depth kept, then a depth pass of one geom group alone: where the group's
    depth is the colour pass's, one of its geoms is what the pixel shows. ``mujoco.Renderer`` reads either the
    colour or the depth of a render, so this holds its own GL and render contexts (MuJoCo's public calls, in the
    order ``mujoco.Renderer`` makes them, so that its colour frames are the same to the bit)."""

    def __init__(self, model: mujoco.MjModel, camera: str, size: tuple[int, int]) -> None:
        height, width = size
        self._model = model
        self._gl = gl_context.GLContext(width, height)
        self._gl.make_current()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR  # 0 where nothing is drawn, larger nearer
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        self._scene = mujoco.MjvScene(model, maxgeom=10000)  # mujoco.Renderer's default
        self._group_scene = mujoco.MjvScene(model, maxgeom=10000)
        self._option = mujoco.MjvOption()
        self._group_options: dict[int, mujoco.MjvOption] = {}
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._depth = np.empty((height, width), np.float32)
        self._group_depth = np.empty((height, width), np.float32)

    def colour(self, data: mujoco.MjData) -> np.ndarray:
        """The HxWx3 colour frame; its depth is kept for :meth:`shown`."""
        self._gl.make_current()
        mujoco.mjv_updateScene(self._model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL.value,
                               self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, self._depth, self._rect, self._context)
        return np.flipud(self._rgb).copy()  # GL's rows run bottom-up

    def shown(self, data: mujoco.MjData, group: int) -> np.ndarray:
        """HxW bool: where a geom of ``group`` is what the last :meth:`colour` frame of ``data`` shows."""
        self._gl.make_current()
        mujoco.mjv_updateScene(self._model, data, self._group_option(group), None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self._group_scene)
        self._group_scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False  # depth only: no sky, no lighting
        self._group_scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        mujoco.mjr_render(self._rect, self._group_scene, self._context)
        mujoco.mjr_readPixels(None, self._group_depth, self._rect, self._context)
        # the same triangles give the same depth to the bit: the group's pixel is the one seen where it is as near
        return np.flipud((self._group_depth > 0) & (self._group_depth >= self._depth)).copy()

    def _group_option(self, group: int) -> mujoco.MjvOption:
        if group not in self._group_options:
            option = mujoco.MjvOption()
            option.geomgroup[:] = 0
            option.geomgroup[group] = 1
            self._group_options[group] = option
        return self._group_options[group]

    def close(self) -> None:
        if self._gl is not None:
            self._gl.make_current()
            self._context.free()
            self._gl.free()
            self._gl = None
