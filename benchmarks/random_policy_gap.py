"""Why a random policy lifts ~27 % in pybullet's KukaDiverseObjectEnv and ~3 % in our grasp evaluations.

    .venv/bin/python benchmarks/random_policy_gap.py [--episodes 200] [--pybullet-episodes 200] [--json]

Uniform random actions in [-1, 1], full episodes, success as each env defines it, one factor changed at a time:

- pybullet 3.2.7 ``KukaDiverseObjectEnv`` (``pip install -e '.[bench]'``, ``maxSteps=20`` as in the grasping paper):
  its default 5 training objects, then 1;
- ours (``task=grasp``): its default 5 objects from the ``random`` family, then 1, then one of the six test tools
  alone (what the tools tables evaluate), then the test tools in fives.

The envs and their random-policy episodes are ``benchmarks/bench_grasp_throughput.py``'s. Each row prints its Wilson 95 % interval.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_grasp_throughput import Bench, OurGraspEnv, PybulletKukaDiverseObjectEnv

from skillforge.eval_report import wilson_interval

OURS = {  # label: task overrides
    "ours, 5 random objects (the grasp task's own default)": [],
    "ours, 1 random object": ["task.objects.count=1"],
    "ours, 1 test tool alone (the tools tables)": ["task.objects.set=tools", "task.objects.count=1"],
    "ours, 5 test tools": ["task.objects.set=tools", "task.objects.count=5"],
}
PYBULLET = {"pybullet, 5 training objects (its default)": 5, "pybullet, 1 training object": 1}


def random_episodes(bench: Bench, episodes: int, seed: int) -> dict[str, Any]:
    """``episodes`` random-policy episodes of one of the throughput benchmark's envs: successes and their length."""
    rng = np.random.default_rng(seed)
    steps = sum(bench.episode(rng) for _ in range(episodes))
    return {"successes": int(bench.successes), "episodes": bench.total, "steps_per_episode": steps / episodes}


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
            rows[label] = random_episodes(PybulletKukaDiverseObjectEnv(args.pybullet_episodes, objects, args.seed),
                                          args.pybullet_episodes, args.seed)
    if args.only != "pybullet":
        for label, overrides in OURS.items():
            bench = OurGraspEnv(args.episodes, overrides, args.seed)
            rows[label] = {**random_episodes(bench, args.episodes, args.seed), "overrides": overrides}
            bench.env.close()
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
