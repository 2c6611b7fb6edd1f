"""What the tile task's robot mask (``task.views.robot_mask``) costs a step of the shipped recipe.

    MUJOCO_GL=egl .venv/bin/python benchmarks/tile_mask_cost.py [--calls 300] [--episodes 7]

Interleaved medians over ``--calls`` calls each, in one process: the bottom camera's colour frame, its geom ids
(``CameraRenderer.render_geoms``), the task's mask from them. Then the env step of ``examples/tile_install.yaml``
(80 random actions an episode) with ``render_geoms`` as it is and as it was before session 18, which compared the
ids' types with pybind11's enum object (numpy then compares pixel by pixel in Python), in alternating episodes:
the median ratio of their step medians.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
import torch

from skillforge.render import CameraRenderer
from skillforge.testing import make_env

RECIPE = ["config=examples/tile_install.yaml", "task.views.names=[bottom]", "task.context_pool=4",
          "task.release=at_end", "task.max_steps=80"]


def render_geoms_before(self: CameraRenderer, data: mujoco.MjData, camera: str) -> np.ndarray:
    """``CameraRenderer.render_geoms`` before session 18: the same ids, the enum compared as an object."""
    renderer = self._renderer(self._sizes[camera])
    renderer.update_scene(data, camera=camera)
    renderer.enable_segmentation_rendering()
    try:
        ids, types = np.moveaxis(renderer.render(), -1, 0)
    finally:
        renderer.disable_segmentation_rendering()
    return np.where(types == mujoco.mjtObj.mjOBJ_GEOM, ids, -1)


def interleaved_ms(calls: dict, count: int) -> dict[str, float]:
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(count):
        for name, call in calls.items():
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(values)) * 1e3 for name, values in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--episodes", type=int, default=7, help="episodes of each render_geoms")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as in the env workers
    env = make_env("tile", *RECIPE)
    task = env.unwrapped
    env.reset(seed=0)
    renderer, data, camera = task.renderer, task.data, task.view
    assert np.array_equal(renderer.render_geoms(data, camera), render_geoms_before(renderer, data, camera))
    parts = interleaved_ms({"colour frame": lambda: renderer.render(data, camera),
                            "geom ids": lambda: renderer.render_geoms(data, camera),
                            "geom ids, before": lambda: render_geoms_before(renderer, data, camera),
                            "robot mask": task._robot_pixels}, args.calls)
    print("| 48 x 48, bottom camera | ms (median) |\n|---|---|")
    for name, ms in parts.items():
        print(f"| {name} | {ms:.2f} |")
    now, rng = CameraRenderer.render_geoms, np.random.default_rng(0)
    steps: dict[str, list[float]] = {"now": [], "before": []}
    try:
        for episode in range(2 * args.episodes + 2):  # the first pair warms up
            which = ("now", "before")[episode % 2]
            CameraRenderer.render_geoms = now if which == "now" else render_geoms_before
            env.reset(seed=episode // 2)
            times = []
            for _ in range(80):
                action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
                start = time.perf_counter()
                env.step(action)
                times.append(time.perf_counter() - start)
            if episode >= 2:
                steps[which].append(float(np.median(times)))
    finally:
        CameraRenderer.render_geoms = now
    ratio = np.median(np.array(steps["now"]) / np.array(steps["before"]))
    print(f"\nrecipe step (ms, medians of episodes): now {', '.join(f'{s * 1e3:.1f}' for s in steps['now'])}; "
          f"before {', '.join(f'{s * 1e3:.1f}' for s in steps['before'])}; now / before **{ratio:.2f}**")


if __name__ == "__main__":
    main()
