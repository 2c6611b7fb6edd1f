"""Do the learned rewards rank tile trajectories the way installation does? A check before any RL is spent.

In the learned segment (``task.start=under_cell task.release=at_end``), episodes are run with the expert, with no
motion and with uniform random actions, on validation contexts (seeds 30000+: never a demo, validation or
held-out evaluation context); every reward is computed on the same frames afterwards. A reward worth learning
from gives the expert's episodes the highest return, by a margin over the spread within a policy.

    python benchmarks/reward_ranking.py --episodes 6 --steps 106 [--translator pretrained:tile-translator]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from skillforge.plugins.rewards.lfd.config import TrackingRewardConfig
from skillforge.plugins.rewards.lfd.reward import TrackingReward
from skillforge.plugins.rewards.tile import TileOracle, TileOracleConfig
from skillforge.testing import make_env

POLICIES = ("expert", "still", "random")


def record(env, policy: str, seed: int, steps: int) -> dict:
    task = env.unwrapped
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    first = task.context_observation(obs)["image"]
    frames, quantities = [], []
    for _ in range(steps):
        if policy == "expert":
            action = task.expert_action()
        elif policy == "still":
            action = np.zeros(7, np.float32)
        else:
            action = rng.uniform(-1, 1, 7).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        frames.append(obs["image"])
        quantities.append(info["quantities"])
        if terminated or truncated:
            break
    return {"first": first, "frames": frames, "quantities": quantities, "success": bool(info["success"])}


def episode_return(reward, episode: dict, steps: int) -> float:
    if isinstance(reward, TileOracle):
        return float(sum(reward(q) for q in episode["quantities"]))
    reward.start_episode(episode["first"], steps)
    return float(sum(reward.score(q, f, k + 1) for k, (q, f) in
                     enumerate(zip(episode["quantities"], episode["frames"], strict=True))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--steps", type=int, default=106)
    parser.add_argument("--translator", default="pretrained:tile-translator")
    parser.add_argument("--from-stroke", default="thread")
    parser.add_argument("--omega", type=float, default=0.1)
    args = parser.parse_args()
    env = make_env("tile", "task.start=under_cell", "task.release=at_end", f"task.max_steps={args.steps}")
    base = {"translator": args.translator, "from_stroke": args.from_stroke}
    rewards = {
        "lfd": TrackingReward(TrackingRewardConfig(**base, feature_weight=1.0, image_weight=args.omega), "lfd"),
        "feature_tracking": TrackingReward(TrackingRewardConfig(**base, feature_weight=1.0, image_weight=0.0)),
        "image_tracking": TrackingReward(TrackingRewardConfig(**base, feature_weight=0.0, image_weight=1.0)),
        "generic": TrackingReward(TrackingRewardConfig(**base, feature_weight=1.0, image_weight=args.omega,
                                                       untrained=True)),
        "tile_oracle": TileOracle(TileOracleConfig()),
    }
    table: dict[str, dict[str, list[float]]] = {name: {p: [] for p in POLICIES} for name in rewards}
    successes = {p: 0 for p in POLICIES}
    for k in range(args.episodes):
        for policy in POLICIES:
            episode = record(env, policy, 30_000 + k, args.steps)
            successes[policy] += episode["success"]
            for name, reward in rewards.items():
                table[name][policy].append(episode_return(reward, episode, args.steps))
    print(json.dumps({"successes": successes, "episodes": args.episodes}))
    print(f"| reward | {' | '.join(POLICIES)} | expert's margin over the best other, in its spread |")
    print("|---|" + "---|" * (len(POLICIES) + 1))
    for name, by_policy in table.items():
        means = {p: float(np.mean(v)) for p, v in by_policy.items()}
        spread = float(np.mean([np.std(v) for v in by_policy.values()])) or 1e-12
        margin = (means["expert"] - max(means[p] for p in POLICIES if p != "expert")) / spread
        print(f"| {name} | " + " | ".join(f"{means[p]:.4g}" for p in POLICIES) + f" | {margin:+.2f} |")


if __name__ == "__main__":
    main()
