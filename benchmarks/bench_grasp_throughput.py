"""Full-episode throughput on one core: our grasp env vs PyPI pybullet's KukaDiverseObjectEnv.

    .venv/bin/python benchmarks/bench_grasp_throughput.py [--episodes 60] [--repeats 5] [--json]
        [--cpu 0] [--no-pybullet] [--pybullet-episodes 12] [task.key=value ...]

Both run a uniform random policy with 48x48 RGB observations and 5 objects; every reset, every
drop of the objects and every grasp attempt is inside the timed loop. The process is pinned to one
CPU, so the numbers are per core; torch is never imported. Each env is built once and seeded once;
a repeat times ``--episodes`` further episodes of it, the two envs take turns repeat by repeat (so a
busy moment on a shared machine hits both), and the median over repeats is reported.

The peer is ``pybullet_envs/bullet/kuka_diverse_object_gym_env.py`` from ``pip install
skillforge-robotics[bench]`` (pybullet 3.2.7, gym 0.26.2), with ``maxSteps=20`` as in the paper.
``pybullet_envs/__init__.py`` registers envs that break on current gym, so the module is loaded by
file path; ``pkg_resources`` (gone from setuptools >= 81) is stood in for by ``packaging.version``,
the one name the module uses from it.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def _timed(run_episode: Callable[[], int], episodes: int) -> dict[str, float]:
    steps = 0
    start = time.perf_counter()
    for _ in range(episodes):
        steps += run_episode()
    elapsed = time.perf_counter() - start
    return {"steps_per_s": steps / elapsed, "episodes_per_s": episodes / elapsed, "steps_per_episode": steps / episodes}


class Bench:
    """One env under test: ``run(repeat)`` times ``episodes`` random-policy episodes and counts successes."""

    def __init__(self, episodes: int) -> None:
        self.episodes = episodes
        self.runs: list[dict[str, float]] = []
        self.successes = self.total = 0

    def episode(self, rng: np.random.Generator) -> int:
        raise NotImplementedError

    def run(self, repeat: int) -> None:
        rng = np.random.default_rng(repeat)
        self.runs.append(_timed(lambda: self.episode(rng), self.episodes))

    def summary(self) -> dict[str, Any]:
        keys = self.runs[0].keys()
        return {**{k: statistics.median(r[k] for r in self.runs) for k in keys},
                "runs_steps_per_s": [round(r["steps_per_s"], 2) for r in self.runs],
                "success_rate": self.successes / self.total, "episodes": self.total}


class OurGraspEnv(Bench):
    def __init__(self, episodes: int, overrides: list[str], seed: int = 0) -> None:
        super().__init__(episodes)
        import skillforge  # noqa: F401  (headless rendering defaults)
        from skillforge.config import compose
        from skillforge.env_factory import build_env
        from skillforge.plugin_manager import load_plugins

        registry = load_plugins().registry
        self.cfg = compose(registry, ["task=grasp", "learner=scripted", *overrides])
        self.env = build_env(self.cfg)
        self.env.reset(seed=seed)  # seeded once; later resets draw from its generator, as a learner's do
        self.overrides = overrides

    def episode(self, rng: np.random.Generator) -> int:
        env = self.env
        env.reset()
        steps, done, info = 0, False, {}
        while not done:
            _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
            steps += 1
            done = terminated or truncated
        self.successes += bool(info["success"])
        self.total += 1
        return steps

    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "config": [f"task.{k}={v}" for k, v in _task_summary(self.cfg.task).items()]}


class PybulletKukaDiverseObjectEnv(Bench):
    def __init__(self, episodes: int, num_objects: int = 5, seed: int = 0) -> None:
        super().__init__(episodes)
        import contextlib
        import io
        import random

        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            env_class = load_kuka_diverse_object_env()  # prints gym's deprecation banner and its current_dir
        # One env for all repeats: its reset rebuilds the whole world, and its __del__ disconnects the
        # default physics client, which would cut off an env made after it.
        self.env = env_class(renders=False, isDiscrete=False, maxSteps=20, numObjects=num_objects, width=48,
                             height=48)
        np.random.seed(seed)  # it samples objects with numpy's global generator and places them with `random`
        random.seed(seed)

    def episode(self, rng: np.random.Generator) -> int:
        self.env.reset()
        steps, done, reward = 0, False, 0.0
        while not done:
            _, reward, done, _ = self.env.step(rng.uniform(-1.0, 1.0, 3))
            steps += 1
        self.successes += reward > 0
        self.total += 1
        return steps

    def summary(self) -> dict[str, Any]:
        from importlib.metadata import version

        return {**super().summary(), "version": f"pybullet {version('pybullet')}, gym {version('gym')}"}


def _task_summary(task: Any) -> dict[str, Any]:
    """The keys that set what a step costs, by their dotted names (the grasp config's sections)."""
    keys = ("objects.set", "objects.count", "objects.pool_size", "objects.pool_episodes", "cameras.image_size",
            "cameras.count", "cameras.wrist", "max_steps", "control_dt")
    summary = {}
    for key in keys:
        value = task
        for part in key.split("."):
            value = getattr(value, part)
        summary[key] = value
    return summary


def load_kuka_diverse_object_env() -> type:
    """``KukaDiverseObjectEnv`` imported by file path, past the package ``__init__`` that breaks on current gym."""
    import packaging.version
    import pybullet_data

    if "pkg_resources" not in sys.modules:
        try:
            import pkg_resources  # noqa: F401
        except ImportError:
            shim = types.ModuleType("pkg_resources")
            shim.parse_version = packaging.version.parse  # type: ignore[attr-defined]
            sys.modules["pkg_resources"] = shim
    root = Path(pybullet_data.__file__).resolve().parent.parent / "pybullet_envs"
    for name, path in (("pybullet_envs", root), ("pybullet_envs.bullet", root / "bullet")):
        if name not in sys.modules:
            package = types.ModuleType(name)
            package.__path__ = [str(path)]  # type: ignore[attr-defined]
            sys.modules[name] = package
    module_name = "pybullet_envs.bullet.kuka_diverse_object_gym_env"
    spec = importlib.util.spec_from_file_location(module_name, root / "bullet" / "kuka_diverse_object_gym_env.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module.KukaDiverseObjectEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=60, help="episodes per repeat (ours)")
    parser.add_argument("--pybullet-episodes", type=int, default=12, help="episodes per repeat (pybullet)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cpu", type=int, default=0, help="the one CPU the process is pinned to")
    parser.add_argument("--no-pybullet", action="store_true", help="skip the peer (e.g. pybullet not installed)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("overrides", nargs="*", help="task.key=value overrides for our env")
    args = parser.parse_args()
    os.sched_setaffinity(0, {args.cpu})
    benches: dict[str, Bench] = {"ours": OurGraspEnv(args.episodes, args.overrides)}
    results: dict[str, Any] = {"cpu": args.cpu}
    if not args.no_pybullet:
        try:
            benches["pybullet"] = PybulletKukaDiverseObjectEnv(args.pybullet_episodes)
        except ImportError as exc:
            results["pybullet"] = {"error": f"{exc}; install the bench extra: pip install -e '.[bench]'"}
    for repeat in range(args.repeats):  # interleaved, so a busy moment hits both
        for bench in benches.values():
            bench.run(repeat)
    results.update({name: bench.summary() for name, bench in benches.items()})
    peer = results.get("pybullet", {})
    if "steps_per_s" in peer:
        results["ratio_steps"] = results["ours"]["steps_per_s"] / peer["steps_per_s"]
        results["ratio_episodes"] = results["ours"]["episodes_per_s"] / peer["episodes_per_s"]
    results["torch_imported"] = "torch" in sys.modules
    if args.json:
        print(json.dumps(results))
        return
    for name in ("ours", "pybullet"):
        r = results.get(name)
        if r is None:
            continue
        if "error" in r:
            print(f"{name:9s}: {r['error']}")
            continue
        print(f"{name:9s}: {r['steps_per_s']:7.1f} env steps/s  {r['episodes_per_s']:6.2f} episodes/s  "
              f"{r['steps_per_episode']:4.1f} steps/episode  success {r['success_rate']:.0%} "
              f"({r['episodes']} episodes, median of {args.repeats})")
    if "ratio_steps" in results:
        print(f"ratio    : {results['ratio_steps']:.1f}x env steps/s, {results['ratio_episodes']:.1f}x episodes/s")


if __name__ == "__main__":
    main()
