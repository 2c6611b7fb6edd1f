"""Headless offscreen rendering of a scene's cameras (EGL on machines without a display)."""

from __future__ import annotations

import mujoco
import numpy as np

from skillforge.errors import SceneError


class CameraRenderer:
    """Renders named cameras of one model; one ``mujoco.Renderer`` per image size, reused."""

    def __init__(self, model: mujoco.MjModel, sizes: dict[str, tuple[int, int]]) -> None:
        self._model = model
        self._sizes = dict(sizes)  # camera name -> (height, width)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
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

    def render_all(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        return {name: self.render(data, name) for name in self._sizes}

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
