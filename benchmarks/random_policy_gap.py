"""Why a random policy lifts ~27 % in pybullet's KukaDiverseObjectEnv and ~3 % in our grasp evaluations.

    .venv/bin/python benchmarks/random_policy_gap.py [--episodes 200] [--pybullet-episodes 200] [--json]

Uniform random actions in [-1, 1], full episodes, success as each env defines it, one factor changed at a time:

- pybullet 3.2.7 ``KukaDiverseObjectEnv`` (``pip install -e '.[bench]'``, ``maxSteps=20`` as in the grasping paper):
  its default 5 training objects, then 1;
- ours (``task=grasp``): its default 5 objects from the ``random`` family, then 1, then one of the six test tools
  alone (what the tools tables evaluate), then the test tools in fives.

The peer is loaded as ``benchmarks/bench_grasp_throughput.py`` loads it. Each row prints its Wilson 95 % interval.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import random
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_grasp_throughput import load_kuka_diverse_object_env

from skillforge.eval_report import wilson_interval

OURS = {  # label: task overrides
    "ours, 5 random objects (task default)": [],
    "ours, 1 random object": ["task.objects.count=1"],
    "ours, 1 test tool alone (the tools tables)": ["task.objects.set=tools", "task.objects.count=1"],
    "ours, 5 test tools": ["task.objects.set=tools", "task.objects.count=5"],
}
PYBULLET = {"pybullet, 5 training objects (its default)": 5, "pybullet, 1 training object": 1}


def ours(overrides: list[str], episodes: int, seed: int) -> dict[str, Any]:
    """Random-policy episodes of our grasp env; what the gripper ends up touching is not looked at, only success."""
    from skillforge.config import compose
    from skillforge.env_factory import build_env
    from skillforge.plugin_manager import load_plugins

    env = build_env(compose(load_plugins().registry, ["task=grasp", "learner=scripted", *overrides]))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    successes, steps = 0, 0
    for _ in range(episodes):
        env.reset()
        done, info = False, {}
        while not done:
            _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
            steps += 1
            done = terminated or truncated
        successes += bool(info["success"])
    env.close()
    return {"successes": successes, "episodes": episodes, "steps_per_episode": steps / episodes}


def pybullet(objects: int, episodes: int, seed: int) -> dict[str, Any]:
    """Random-policy episodes of pybullet's env: it ends when the gripper has descended to its grasp height."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        env_class = load_kuka_diverse_object_env()
        env = env_class(renders=False, isDiscrete=False, maxSteps=20, numObjects=objects, width=48, height=48)
    np.random.seed(seed)  # it samples objects with numpy's global generator and places them with `random`
    random.seed(seed)
    rng = np.random.default_rng(seed)
    successes, steps = 0, 0
    for _ in range(episodes):
        env.reset()
        done, reward = False, 0.0
        while not done:
            _, reward, done, _ = env.step(rng.uniform(-1.0, 1.0, 3))
            steps += 1
        successes += reward > 0
    return {"successes": int(successes), "episodes": episodes, "steps_per_episode": steps / episodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="episodes per row of ours")
    parser.add_argument("--pybullet-episodes", type=int, default=200, help="episodes per row of pybullet's")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", choices=("ours", "pybullet"), help="run one env's rows only")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows: dict[str, dict[str, Any]] = {}
    if args.only != "ours":
        for label, objects in PYBULLET.items():
            rows[label] = pybullet(objects, args.pybullet_episodes, args.seed)
    if args.only != "pybullet":
        for label, overrides in OURS.items():
            rows[label] = {**ours(overrides, args.episodes, args.seed), "overrides": overrides}
    for row in rows.values():
        lo, hi = wilson_interval(row["successes"], row["episodes"])
        row.update(success_rate=row["successes"] / row["episodes"], ci95=[lo, hi])
    if args.json:
        print(json.dumps(rows))
        return
    print("| env | success | 95 % CI | steps an episode |")
    print("|---|---|---|---|")
    for label, r in rows.items():
        print(f"| {label} | {r['successes']} / {r['episodes']} ({r['success_rate']:.1%}) | "
              f"{r['ci95'][0]:.1%}–{r['ci95'][1]:.1%} | {r['steps_per_episode']:.1f} |")


if __name__ == "__main__":
    main()
