"""Soak: thousands of resets and short episodes per task, with the process's memory, open files and threads
sampled as it goes. A leak (MjData, renderers, compiled pools, cached goals) shows as a rising line.

    MUJOCO_GL=egl python benchmarks/soak.py --episodes 10000 [--tasks reach,grasp,tile] [--steps 3]
    MUJOCO_GL=egl python benchmarks/soak.py --traced-runs 200 --traced-episodes 2000

Prints one JSON row per task: resident memory (MiB) after the first tenth of the episodes (warm caches, first
pool compiled) and at the end, its peak, the growth per 1,000 episodes over the last nine tenths, and the open
file descriptors and threads at both points.

``--traced-runs`` soaks the Rerun tracer instead, through the real CLI in this process: that many traced reach
runs one after another (each opens a recording stream and must close it), then one traced run of
``--traced-episodes`` episodes (the stream must not hold what it already wrote), memory sampled as they go.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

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


def soak_traced(runs: int, episodes: int, root: Path) -> list[dict]:
    """Many traced runs in one process, then one long traced run: memory, open files and threads as they go."""
    from skillforge.cli import main as run_cli

    def cli(argv: list[str]) -> int:
        with contextlib.redirect_stdout(io.StringIO()):  # each run prints its directory
            return run_cli(argv)

    rows = []
    argv = ["run", "task=reach", "learner=scripted", "task.max_steps=20", f"run.root={root}"]
    samples: list[tuple[int, float]] = []
    start, warm = time.perf_counter(), max(1, runs // 10)
    at_warm: dict[str, float] = {}
    for k in range(runs):
        if cli([*argv, "run.episodes=2"]) != 0:
            raise SystemExit(f"traced run {k} failed")
        for run_dir in root.glob("reach-scripted/*"):  # keep the disk flat: the recordings are not the point
            shutil.rmtree(run_dir)
        samples.append((k, resident_mib()))
        if k == warm:
            at_warm = {"rss_mib": resident_mib(), "open_files": open_files(), "threads": threading.active_count()}
    late = [(k, m) for k, m in samples if k >= warm]
    slope = float(np.polyfit([k for k, _ in late], [m for _, m in late], 1)[0] * 100) if len(late) > 2 else 0.0
    rows.append({"soak": "traced runs", "runs": runs, "episodes_each": 2, "seconds": round(time.perf_counter() - start, 1),
                 "rss_mib_after_warmup": round(at_warm.get("rss_mib", float("nan")), 1),
                 "rss_mib_end": round(samples[-1][1], 1), "rss_growth_mib_per_100_runs": round(slope, 2),
                 "open_files": [at_warm.get("open_files"), open_files()],
                 "threads": [at_warm.get("threads"), threading.active_count()]})

    during: list[tuple[float, float]] = []
    done = threading.Event()

    def sample() -> None:
        while not done.wait(0.5):
            during.append((time.perf_counter(), resident_mib()))

    sampler = threading.Thread(target=sample, daemon=True)
    start = time.perf_counter()
    sampler.start()
    try:
        if cli([*argv, f"run.episodes={episodes}"]) != 0:
            raise SystemExit("the long traced run failed")
    finally:
        done.set()
        sampler.join()
    (run_dir,) = root.glob("reach-scripted/*")
    size = (run_dir / "trace.rrd").stat().st_size / 2**20
    shutil.rmtree(run_dir)
    seconds = time.perf_counter() - start
    tenth = [m for t, m in during if t - start >= seconds / 10]
    rows.append({"soak": "one long traced run", "episodes": episodes, "seconds": round(seconds, 1),
                 "recording_mib": round(size, 1),
                 "rss_mib_after_first_tenth": round(tenth[0], 1) if tenth else None,
                 "rss_mib_end": round(during[-1][1], 1) if during else None,
                 "rss_mib_peak": round(max(m for _, m in during), 1) if during else None,
                 "rss_mib_at_10_30_50_70_90_percent": [round(during[int(len(during) * f)][1], 1)
                                                       for f in (0.1, 0.3, 0.5, 0.7, 0.9)] if during else None})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--tasks", default="reach,grasp,tile")
    parser.add_argument("--traced-runs", type=int, default=0, help="soak the Rerun tracer instead (see above)")
    parser.add_argument("--traced-episodes", type=int, default=2000)
    args = parser.parse_args()
    if args.traced_runs:
        with tempfile.TemporaryDirectory() as root:
            for row in soak_traced(args.traced_runs, args.traced_episodes, Path(root)):
                print(json.dumps(row), flush=True)
        return
    for task in args.tasks.split(","):
        print(json.dumps(soak(task, args.episodes, args.steps)), flush=True)


if __name__ == "__main__":
    main()
