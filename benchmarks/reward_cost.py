"""What a learned reward costs beside an env step: the issue's budget is 25 % of the step.

The same seeds and actions are stepped with each reward in the learned tile segment; a step's time is measured
around ``env.step`` and the reward's share is (step with it - step with tile_oracle) / step with tile_oracle,
as the median over ``--repeats`` interleaved rounds (this machine is noisy), with torch on one thread as in
the learners' env workers. The episode start (one translation
of every demonstration frame, then cached per context) is reported apart.

    python benchmarks/reward_cost.py --steps 80 --episodes 3 --repeats 5
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from skillforge.testing import make_env

TRANSLATOR = ["reward.translator=pretrained:tile-translator", "reward.from_stroke=thread"]
REWARDS = {  # label: the reward's overrides
    "tile_oracle": ["reward=tile_oracle"],
    "feature_tracking": ["reward=feature_tracking", *TRANSLATOR],
    "image_tracking": ["reward=image_tracking", *TRANSLATOR],
    "lfd": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.1"],
    "lfd, timing=nearest (examples/tile_install.yaml)": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.005",
                                                         "reward.timing=nearest", "reward.difference=true"],
}
SEGMENT = ["task.start=under_cell", "task.release=at_end", "task.context_pool=4"]


def time_round(env, episodes: int, steps: int) -> tuple[float, float]:
    """Median seconds per step and per reset over ``episodes`` episodes of random actions."""
    step_times, reset_times = [], []
    rng = np.random.default_rng(0)
    for k in range(episodes):
        t = time.perf_counter()
        env.reset(seed=k)
        reset_times.append(time.perf_counter() - t)
        for _ in range(steps):
            action = rng.uniform(-1, 1, 7).astype(np.float32)
            t = time.perf_counter()
            env.step(action)
            step_times.append(time.perf_counter() - t)
    return float(np.median(step_times)), float(np.median(reset_times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=80)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)  # as in the learners' env workers (plugins/learners/policies/workers.py)
    envs = {name: make_env("tile", *SEGMENT, f"task.max_steps={args.steps}", *extra)
            for name, extra in REWARDS.items()}
    for env in envs.values():  # plan the pooled contexts and translate their goals once
        time_round(env, 4, 1)
    rounds: dict[str, list[tuple[float, float]]] = {name: [] for name in envs}
    for _ in range(args.repeats):
        for name, env in envs.items():
            rounds[name].append(time_round(env, args.episodes, args.steps))
    base = [step for step, _ in rounds["tile_oracle"]]
    print("| reward | step (ms, median) | reward's share of a step | reset (ms, median, cached goals) |")
    print("|---|---|---|---|")
    for name, values in rounds.items():
        steps = [step for step, _ in values]
        share = float(np.median([(s - b) / b for s, b in zip(steps, base, strict=True)]))
        reset = float(np.median([r for _, r in values]))
        print(f"| {name} | {np.median(steps) * 1000:.2f} | {share * 100:+.1f} % | {reset * 1000:.1f} |")


if __name__ == "__main__":
    main()
