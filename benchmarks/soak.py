"""Soak: thousands of resets and short episodes per task, with the process's memory, open files and threads
sampled as it goes. A leak (MjData, renderers, compiled pools, cached goals) shows as a rising line.

    MUJOCO_GL=egl python benchmarks/soak.py --episodes 10000 [--tasks reach,grasp,tile] [--steps 3]

Prints one JSON row per task: resident memory (MiB) after the first tenth of the episodes (warm caches, first
pool compiled) and at the end, its peak, the growth per 1,000 episodes over the last nine tenths, and the open
file descriptors and threads at both points.
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time

import numpy as np

from skillforge.testing import make_env

TASK_OVERRIDES = {
    "reach": [],
    "grasp": [],
    "tile": ["task.start=under_cell", "task.release=seat", "task.context_pool=8"],  # resets plan nothing
}


def resident_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def open_files() -> int:
    return len(os.listdir("/proc/self/fd"))


def soak(task: str, episodes: int, steps: int) -> dict:
    env = make_env(task, *TASK_OVERRIDES[task], f"task.max_steps={steps}")
    rng = np.random.default_rng(0)
    samples: list[tuple[int, float]] = []
    warm = max(1, episodes // 10)
    start = time.perf_counter()
    at_warm: dict[str, float] = {}
    for k in range(episodes):
        env.reset(seed=k)
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            if terminated or truncated:
                break
        if k % 50 == 0 or k == episodes - 1:
            samples.append((k, resident_mib()))
        if k == warm:
            at_warm = {"rss_mib": resident_mib(), "open_files": open_files(), "threads": threading.active_count()}
    env.close()
    late = [(k, m) for k, m in samples if k >= warm]
    slope = float(np.polyfit([k for k, _ in late], [m for _, m in late], 1)[0] * 1000) if len(late) > 2 else 0.0
    return {"task": task, "episodes": episodes, "steps_per_episode": steps,
            "seconds": round(time.perf_counter() - start, 1),
            "rss_mib_after_warmup": round(at_warm.get("rss_mib", float("nan")), 1),
            "rss_mib_end": round(samples[-1][1], 1), "rss_mib_peak": round(max(m for _, m in samples), 1),
            "rss_growth_mib_per_1000_episodes": round(slope, 2),
            "open_files": [at_warm.get("open_files"), open_files()],
            "threads": [at_warm.get("threads"), threading.active_count()]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--tasks", default="reach,grasp,tile")
    args = parser.parse_args()
    for task in args.tasks.split(","):
        print(json.dumps(soak(task, args.episodes, args.steps)), flush=True)


if __name__ == "__main__":
    main()
