"""Where each episode of a tile policy ends, and whether the arm's seat installed what the policy brought to it.

Per validation seed (reset as an evaluation, then started ``--share`` of the way along the expert's learned
segment, as benchmarks/tile_start_shares.py does): whether the held tile reached the seat region (the arm then
seats it, ``task.release=seat``), at which step, whether it was installed, and the tile's last offset from the
cell's centre, height above its rest and tilt. ``--extra-lift`` raises the seat's clearing lift above the webs for
this probe only (a question about the seat, not a setting).

    MUJOCO_GL=egl python benchmarks/tile_seat_ends.py RUN/checkpoints/model_N.pt --share 0.4 --seeds 30000:30004 \
        task.grid.open_beyond=true task.seat.max_yaw_deg=46 [--extra-lift 0.03]
"""

from __future__ import annotations

import argparse

import numpy as np
from tile_start_shares import SEGMENT

from skillforge.plugins.learners.policies.policy import load_policy
from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="a tile PPO checkpoint or policy file")
    parser.add_argument("--share", type=float, default=0.4, help="where along the way each episode starts")
    parser.add_argument("--seeds", default="30000:30004", help="validation seeds, start:stop")
    parser.add_argument("--extra-lift", type=float, default=0.0, help="m added to the seat's lift over the webs")
    parser.add_argument("overrides", nargs="*", help="more task overrides, as the run's (task.grid.open_beyond=true)")
    args = parser.parse_intermixed_args()  # the overrides may come after the options
    env = make_env("tile", *SEGMENT, *args.overrides)
    task, act = env.unwrapped, load_policy(args.policy).act
    seat = task._seat

    def lifted_seat() -> None:  # the seat's clearing height follows grid.web_height; only while it runs
        task.config.grid.web_height += args.extra_lift
        try:
            seat()
        finally:
            task.config.grid.web_height -= args.extra_lift

    task._seat = lifted_seat
    start, stop = map(int, args.seeds.split(":"))
    reached = installed = 0
    for seed in range(start, stop):
        obs, _ = env.reset(seed=seed, options={"evaluation": True})
        if args.share > 0:
            start_under_cell(task, args.share)
            task.controller.reset(task.arm_qpos())
            obs = task.observe()
        seated_at = None
        for step in range(task.config.max_steps):
            obs, _, terminated, truncated, info = env.step(np.asarray(act(obs), np.float32).reshape(7))
            seated_at = step + 1 if task.seated and seated_at is None else seated_at
            if terminated or truncated:
                break
        q = info["quantities"]
        reached += task.seated
        installed += bool(info["success"])
        print(f"{seed}: seat reached {'at step ' + str(seated_at) if seated_at else 'no'}, installed "
              f"{bool(info['success'])}, ends {q['tile_offset'] * 1000:.0f} mm off, "
              f"{q['tile_height_error'] * 1000:+.0f} mm high, {q['tile_tilt_deg']:.0f}° tilt", flush=True)
    print(f"seat reached {reached} / {stop - start}, installed {installed} / {stop - start}")


if __name__ == "__main__":
    main()
