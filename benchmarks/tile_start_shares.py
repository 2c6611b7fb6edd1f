"""A tile policy against the zero action from shares of the way along the learned segment (validation contexts).

Each seed's context is reset as an evaluation (fresh, not the training pool), then the episode is started that
share of the way along the scripted expert's learned segment (``start_under_cell``) and run for up to 80 steps
with the policy's deterministic action or with no motion. The seat settings are those of
examples/tile_install.yaml. Prints the installed count per share.

    MUJOCO_GL=egl python benchmarks/tile_start_shares.py RUN/checkpoints/model_75.pt --shares 0.95 0.9
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from skillforge.plugins.learners.policies.policy import load_policy
from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env

SEGMENT = ["reward=tile_oracle", "task.start=under_cell", "task.release=seat", "task.seat.when=inside",
           "task.seat.miss=hold", "task.seat.max_yaw_deg=10", "task.suction.max_force=1e9", "task.max_steps=80",
           "task.actions.move_scale=0.035", "task.actions.turn_scale=0.1", "task.actions.frame=tool",
           "task.views.render=false"]


def installed(env, act, seed: int, share: float) -> bool:
    task = env.unwrapped
    obs, _ = env.reset(seed=seed, options={"evaluation": True})
    if share > 0:
        start_under_cell(task, share)
        task.controller.reset(task.arm_qpos())
        obs = task.observe()
    for _ in range(task.config.max_steps):
        obs, _, terminated, truncated, info = env.step(np.asarray(act(obs), np.float32).reshape(7))
        if terminated or truncated:
            break
    return bool(info["success"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", type=Path, help="a tile PPO checkpoint or policy file")
    parser.add_argument("--shares", type=float, nargs="+", default=[1.0, 0.9, 0.75, 0.5, 0.0])
    parser.add_argument("--seeds", default="30000:30006", help="validation seeds, start:stop")
    parser.add_argument("--no-zero", action="store_true", help="skip the zero action's row")
    parser.add_argument("overrides", nargs="*", help="more task overrides, as the run's (task.grid.open_beyond=true)")
    args = parser.parse_args()
    start, stop = map(int, args.seeds.split(":"))
    env = make_env("tile", *SEGMENT, *args.overrides)
    policy = load_policy(args.policy)
    rows = {"policy": policy.act} | ({} if args.no_zero else {"zero action": lambda obs: np.zeros(7, np.float32)})
    print("| | " + " | ".join(f"{s:g}" for s in args.shares) + " |")
    print("|---|" + "---|" * len(args.shares))
    for name, act in rows.items():
        counts = [sum(installed(env, act, seed, share) for seed in range(start, stop)) for share in args.shares]
        print(f"| {name} | " + " | ".join(f"{c} / {stop - start}" for c in counts) + " |")


if __name__ == "__main__":
    main()
