"""Median time to render one 48x48 RGB frame of the reach scene, learning settings vs MuJoCo defaults.

    .venv/bin/python benchmarks/bench_render.py [--frames 200] [--repeats 5] [--json]

Learning cameras use no shadow map and no multisampling; the default visual settings are measured on
the same scene for the ratio.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mujoco

import skillforge  # noqa: F401  (sets MUJOCO_GL=egl when headless)
from skillforge.config import compose
from skillforge.plugin_manager import load_plugins


def median_ms(renderer: mujoco.Renderer, data: mujoco.MjData, camera: str, frames: int, repeats: int) -> float:
    per_repeat = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(frames):
            renderer.update_scene(data, camera=camera)
            renderer.render()
        per_repeat.append((time.perf_counter() - start) / frames * 1e3)
    return statistics.median(per_repeat)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    registry = load_plugins().registry
    cfg = compose(registry, ["task=reach", "learner=scripted"])
    robot = cfg.specs["robot"].factory(cfg.robot)
    env = cfg.specs["task"].factory(cfg.task, robot=robot)
    env.reset(seed=0)
    camera = cfg.task.camera.name
    fast = mujoco.Renderer(env.model, 48, 48)
    results = {"learning_settings_ms": median_ms(fast, env.data, camera, args.frames, args.repeats)}
    slow_model = env.model
    slow_model.vis.quality.shadowsize = 4096  # MuJoCo's defaults
    slow_model.vis.quality.offsamples = 4
    slow_model.light_castshadow[:] = True  # MuJoCo lights cast shadows by default; ours do not
    slow = mujoco.Renderer(slow_model, 48, 48)
    results["mujoco_default_ms"] = median_ms(slow, env.data, camera, max(20, args.frames // 10), args.repeats)
    results["ratio"] = results["mujoco_default_ms"] / results["learning_settings_ms"]
    if args.json:
        print(json.dumps(results))
    else:
        print(f"48x48 frame, learning settings : {results['learning_settings_ms']:.2f} ms (median of {args.repeats})")
        print(f"48x48 frame, MuJoCo defaults   : {results['mujoco_default_ms']:.2f} ms")
        print(f"ratio                          : {results['ratio']:.1f}x")


if __name__ == "__main__":
    main()
