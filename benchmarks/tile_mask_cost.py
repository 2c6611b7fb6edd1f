"""What the tile task's robot mask (``task.views.robot_mask``) costs a step of the shipped recipe.

    MUJOCO_GL=egl .venv/bin/python benchmarks/tile_mask_cost.py [--calls 300] [--episodes 7]

Interleaved medians over ``--calls`` calls each, in one process: the bottom camera's colour frame, its geom ids
(``CameraRenderer.render_geoms``, a segmentation pass of the whole scene), the colour frame with the mask from those
ids (how the task made it up to session 18), and the colour frame with the mask from a depth pass of the robot's
geoms alone (``CameraRenderer.render_with_group``, how it makes it now). Then the env step of
``examples/tile_install.yaml`` (80 random actions an episode) with either, in alternating episodes: the median
ratio of their step medians. Both ways give the same frames and masks, to the pixel (asserted on every step).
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
DEPTH_PASS = CameraRenderer.render_with_group


def render_with_ids(self: CameraRenderer, data: mujoco.MjData, camera: str, group: int) -> tuple[np.ndarray, ...]:
    """``render_with_group`` as the task made its mask up to session 18: the colour frame, then the whole scene's
    geom ids, the group's among them."""
    return self.render(data, camera), np.isin(self.render_geoms(data, camera),
                                              np.flatnonzero(self._model.geom_group == group))


def checked(self: CameraRenderer, data: mujoco.MjData, camera: str, group: int) -> tuple[np.ndarray, ...]:
    image, shown = DEPTH_PASS(self, data, camera, group)
    image_ids, shown_ids = render_with_ids(self, data, camera, group)
    assert np.array_equal(image, image_ids) and np.array_equal(shown, shown_ids), "the two masks differ"
    return image, shown


def interleaved_ms(calls: dict, count: int) -> dict[str, float]:
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(count):
        for name, call in calls.items():
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(values)) * 1e3 for name, values in times.items()}


def run_episode(env, rng: np.random.Generator, seed: int) -> float:
    env.reset(seed=seed)
    times = []
    for _ in range(80):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        start = time.perf_counter()
        env.step(action)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    from skillforge.tasks.tile.env import ROBOT_GROUP

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--episodes", type=int, default=7, help="episodes of each way")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as in the env workers
    env = make_env("tile", *RECIPE)
    task = env.unwrapped
    renderer, data, camera = task.renderer, task.data, task.view
    CameraRenderer.render_with_group = checked
    try:
        run_episode(env, np.random.default_rng(1), 100)  # every step's frame and mask both ways, compared
    finally:
        CameraRenderer.render_with_group = DEPTH_PASS
    parts = interleaved_ms({"colour frame": lambda: renderer.render(data, camera),
                            "geom ids": lambda: renderer.render_geoms(data, camera),
                            "colour frame and mask, from the ids": lambda: render_with_ids(renderer, data, camera,
                                                                                         ROBOT_GROUP),
                            "colour frame and mask, depth pass": lambda: renderer.render_with_group(data, camera,
                                                                                                  ROBOT_GROUP)},
                           args.calls)
    print("| 48 x 48, bottom camera | ms (median) |\n|---|---|")
    for name, ms in parts.items():
        print(f"| {name} | {ms:.2f} |")
    rng = np.random.default_rng(0)
    steps: dict[str, list[float]] = {"depth pass": [], "ids": []}
    try:
        for episode in range(2 * args.episodes + 2):  # the first pair warms up
            which = ("depth pass", "ids")[episode % 2]
            CameraRenderer.render_with_group = DEPTH_PASS if which == "depth pass" else render_with_ids
            median = run_episode(env, rng, episode // 2)
            if episode >= 2:
                steps[which].append(median)
    finally:
        CameraRenderer.render_with_group = DEPTH_PASS
    ratio = np.median(np.array(steps["depth pass"]) / np.array(steps["ids"]))
    print(f"\nrecipe step (ms, medians of episodes): depth pass {', '.join(f'{s * 1e3:.1f}' for s in steps['depth pass'])}"
          f"; ids {', '.join(f'{s * 1e3:.1f}' for s in steps['ids'])}; depth pass / ids **{ratio:.2f}**")


if __name__ == "__main__":
    main()
