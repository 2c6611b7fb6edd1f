"""Where tile policies leave the tile, as the learned reward sees it (validation contexts, both views).

Each policy runs its deterministic episode from ``--share`` of the way in each context and view; its last frame is
scored by ``reward=lfd`` (the example's settings, ``timing=nearest``): the phase score (how far along the
demonstrations it looks, 0 to 1) and the goal term (the image distance to the translated demonstrations' last
frame, the installed look, as a share of the context frame's: ``reward.goal_weight``), with the robot's pixels
shown and left out (``reward.robot_pixels=masked``). A row for the scripted expert's way gives the same terms along
it. A term that tells the policies apart is one a reward could pay the difference with.

    MUJOCO_GL=egl python benchmarks/tile_end_looks.py TRANSLATOR FAILING.pt INSTALLING.pt --share 0.35 \
        task.grid.open_beyond=true task.seat.max_yaw_deg=46
"""

from __future__ import annotations

import argparse

import numpy as np
from tile_start_shares import SEGMENT

from skillforge.plugins.learners.policies.policy import load_policy
from skillforge.plugins.rewards.lfd.config import LfdConfig
from skillforge.plugins.rewards.lfd.reward import TrackingReward
from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env

WAY = (0.0, 0.2, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)


def terms(rewards: dict[str, TrackingReward], observation) -> dict[str, float]:
    """The phase score and the goal term, shown and masked, of one frame."""
    out = {}
    for name, reward in rewards.items():
        value = reward.score({}, observation, 1)
        out[f"goal, robot {name}"] = reward.last_terms["goal"]
        out["phase"] = value + reward.config.goal_weight * reward.last_terms["goal"]  # the same in both
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("translator", help="the context translator the reward uses (a translator.pt)")
    parser.add_argument("items", nargs="+", help="tile PPO checkpoints (.pt), then task overrides, as the run's")
    parser.add_argument("--share", type=float, default=0.35, help="where along the way the episodes start")
    parser.add_argument("--seeds", default="30000:30006", help="validation seeds, start:stop")
    args = parser.parse_args()
    policies = [item for item in args.items if "=" not in item]
    overrides = [item for item in args.items if "=" in item]
    start, stop = map(int, args.seeds.split(":"))
    env = make_env("tile", *SEGMENT, "task.views.render=true", "task.views.robot_mask=true", *overrides)
    task = env.unwrapped
    rewards = {pixels: TrackingReward(LfdConfig(translator=args.translator, from_stroke="thread", image_weight=0.005,
                                                timing="nearest", goal_weight=1.0, robot_pixels=pixels))
               for pixels in ("shown", "masked")}
    acts = {path: load_policy(path).act for path in policies}
    rows: dict[tuple[str, str], list[dict[str, float]]] = {}
    for seed in range(start, stop):
        for view in task.config.views.names:
            options = {"evaluation": True, "view": view}
            obs, _ = env.reset(seed=seed, options=options)
            for reward in rewards.values():
                reward.start_episode(task.context_observation(obs), task.config.max_steps)
            for share in WAY:
                start_under_cell(task, share)
                rows.setdefault((f"expert's way at {share:g}", view), []).append(terms(rewards, task.observe()))
            for path, act in acts.items():
                obs, _ = env.reset(seed=seed, options=options)
                start_under_cell(task, args.share)
                task.controller.reset(task.arm_qpos())
                obs = task.observe()
                for _ in range(task.config.max_steps):
                    obs, _, terminated, truncated, info = env.step(np.asarray(act(obs), np.float32).reshape(7))
                    if terminated or truncated:
                        break
                ended = terms(rewards, obs) | {"installed": float(info["success"])}
                rows.setdefault((f"{path} from {args.share:g}", view), []).append(ended)
    names = ["phase", "goal, robot shown", "goal, robot masked"]
    print("| | view | installed | " + " | ".join(f"{n} (median)" for n in names) + " |")
    print("|---|---|---|" + "---|" * len(names))
    for (what, view), ends in rows.items():
        count = f"{int(sum(e['installed'] for e in ends))} / {len(ends)}" if "installed" in ends[0] else ""
        print(f"| {what} | {view} | {count} | " + " | ".join(f"{np.median([e[n] for e in ends]):.3f}" for n in names)
              + " |")


if __name__ == "__main__":
    main()
