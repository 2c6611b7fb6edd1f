"""How precise must the learned tile segment be, and can the learned rewards see that precision?

Three probes on the learned segment (``task.start=under_cell task.release=at_end``), validation contexts (seeds
30000+; never a demo, validation or held-out evaluation context):

1. **action noise**: the scripted expert with Gaussian noise of std ``sigma`` (in action units, the policy's own
   scale) added to every step's motion; its waypoint arrival widened to the noise so that it still goes on;
2. **a lateral offset**: the expert exact, but its last poses (over the cell, lowering, seat) shifted by ``dx``
   metres or turned by a tool yaw of ``yaw`` degrees;
3. **what the rewards see**: the noisy episodes of (1) scored by each learned-reward form; the Spearman rank
   correlation of an episode's return with its true outcome (the task's ``progress`` at the end), and whether
   the seated tiles score apart from the near misses (a tile left on the webs next to its seat).

    MUJOCO_GL=egl python benchmarks/tile_tolerance.py --contexts 6 [--translator pretrained:tile-translator]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from scipy.stats import spearmanr

from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.rewards.lfd.config import TrackingRewardConfig
from skillforge.plugins.rewards.lfd.reward import TrackingReward
from skillforge.testing import make_env

STEPS = 100
SEAT_PHASES = ("over_cell", "lower", "seat")


def make_segment_env(release: str = "at_end"):
    return make_env("tile", "task.start=under_cell", f"task.release={release}", f"task.max_steps={STEPS}",
                    "task.context_pool=64", "task.actions.move_scale=0.035", "task.actions.turn_scale=0.1")


def hold_over_cell(task) -> None:
    """With ``task.release=seat`` the arm seats a tile in reach: the expert stops over the cell and holds it there."""
    if task.config.release == "seat":
        expert = task.scripted_expert
        expert.path = expert.path[:max(i for i, p in enumerate(expert.path) if p.phase == "over_cell") + 1]


def noisy_episode(env, seed: int, sigma: float) -> dict:
    task = env.unwrapped
    obs, _ = env.reset(seed=seed)
    hold_over_cell(task)
    expert = task.scripted_expert
    expert.arrival = (max(2e-3, 2.5 * sigma * task.config.actions.move_scale),
                      max(1e-2, 2.5 * sigma * task.config.actions.turn_scale))
    rng = np.random.default_rng(seed + 7)
    first = task.context_observation(obs)["image"]
    frames, info = [], {}
    for _ in range(STEPS):
        action = task.expert_action().astype(np.float32)
        action[:6] += sigma * rng.standard_normal(6)
        obs, _, terminated, truncated, info = env.step(np.clip(action, -1, 1))
        frames.append(obs["image"])
        if terminated or truncated:
            break
    q = info["quantities"]
    return {"sigma": sigma, "seed": seed, "first": first, "frames": frames, "success": bool(info["success"]),
            "progress": float(q["progress"]), "offset": float(q["tile_offset"]),
            "height_error": float(q["tile_height_error"])}


def offset_episode(env, seed: int, dx: float = 0.0, yaw_deg: float = 0.0) -> bool:
    task = env.unwrapped
    env.reset(seed=seed)
    expert = task.scripted_expert
    turn = Rotation.from_euler("z", np.radians(yaw_deg)).as_matrix()
    for i, point in enumerate(expert.path):
        if point.phase in SEAT_PHASES:
            expert.path[i] = replace(point, pos=point.pos + np.array([dx, 0.0, 0.0]), rot=turn @ point.rot)
    hold_over_cell(task)
    info = {}
    for _ in range(STEPS):
        _, _, terminated, truncated, info = env.step(task.expert_action())
        if terminated or truncated:
            break
    return bool(info["success"])


def reward_forms(reward: TrackingReward, episode: dict) -> dict[str, float]:
    """Returns of the reward forms worth comparing, from one encoding of each frame."""
    reward.start_episode(episode["first"], STEPS)
    goal = reward.goal
    images = torch.stack([frames_to_tensor(f, reward.demos.device) for f in episode["frames"]])
    with torch.no_grad():
        features = reward.demos.model.encoder(images)[0]
    index = [reward.goal_index(k + 1) for k in range(len(images))]
    feature = -((features - goal.features[index]) ** 2).mean(1)  # eq. (8), time-aligned
    image = -((images - goal.images[index]) ** 2).mean((1, 2, 3))  # eq. (9)
    final = -((features - goal.features[-1]) ** 2).mean(1)  # against the demonstrations' last frame only
    return {"feature_tracking": float(feature.sum()), "image_tracking": float(image.sum()),
            "lfd (w=0.1)": float((feature + 0.1 * image).sum()), "lfd (w=0.005)": float((feature + 0.005 * image).sum()),
            "final frame, last 5 steps": float(final[-5:].mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--contexts", type=int, default=6)
    parser.add_argument("--sigmas", default="0,0.1,0.2,0.3,0.5")
    parser.add_argument("--translator", default="pretrained:tile-translator")
    parser.add_argument("--release", default="at_end", help="at_end, or seat (the arm seats a tile in reach)")
    parser.add_argument("--no-rewards", action="store_true", help="skip probe 3")
    args = parser.parse_args()
    env = make_segment_env(args.release)
    seeds = [30_000 + k for k in range(args.contexts)]

    episodes = [noisy_episode(env, s, float(sigma)) for sigma in args.sigmas.split(",") for s in seeds]
    noise = {e["sigma"]: 0 for e in episodes}
    for e in episodes:
        noise[e["sigma"]] += e["success"]
    print(json.dumps({"action noise: installed of": args.contexts, "by sigma": noise}))

    offsets = {f"dx={dx * 1000:g} mm": sum(offset_episode(env, s, dx=dx) for s in seeds) for dx in (0.002, 0.004, 0.008)}
    offsets |= {f"yaw={y:g} deg": sum(offset_episode(env, s, yaw_deg=y) for s in seeds) for y in (0.25, 0.5, 1.0)}
    print(json.dumps({"shifted seat: installed of": args.contexts, "by shift": offsets}))

    if args.no_rewards:
        return
    print("| reward form | translator | Spearman with final progress | seated | near misses (progress > 0.6) |")
    print("|---|---|---|---|---|")
    for untrained in (False, True):
        reward = TrackingReward(TrackingRewardConfig(translator=args.translator, from_stroke="thread",
                                                     image_weight=0.1, untrained=untrained))
        scores = [reward_forms(reward, e) for e in episodes]
        truth = [e["progress"] for e in episodes]
        for form in scores[0]:
            values = [s[form] for s in scores]
            seated = [v for v, e in zip(values, episodes, strict=True) if e["success"]]
            near = [v for v, e in zip(values, episodes, strict=True) if not e["success"] and e["progress"] > 0.6]
            print(f"| {form} | {'untrained' if untrained else 'trained'} | {spearmanr(values, truth)[0]:+.2f} | "
                  f"{np.mean(seated):.4g} ± {np.std(seated):.2g} | "
                  f"{np.mean(near) if near else float('nan'):.4g} ± {np.std(near) if near else float('nan'):.2g} |")


if __name__ == "__main__":
    main()
