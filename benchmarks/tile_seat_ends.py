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

from tile_start_shares import SEGMENT, installed

from skillforge.plugins.learners.policies.policy import load_policy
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
    reached = installs = 0
    for seed in range(start, stop):
        ends: list[dict] = []
        ok = installed(env, act, seed, args.share, ends=ends)  # tile_start_shares.py's episode
        q = ends[0]
        reached += q["seated_at"] is not None
        installs += ok
        print(f"{seed}: seat reached {'at step ' + str(q['seated_at']) if q['seated_at'] else 'no'}, installed "
              f"{ok}, ends {q['tile_offset'] * 1000:.0f} mm off, "
              f"{q['tile_height_error'] * 1000:+.0f} mm high, {q['tile_tilt_deg']:.0f}° tilt", flush=True)
    print(f"seat reached {reached} / {stop - start}, installed {installs} / {stop - start}")

if __name__ == "__main__":
    main()
