"""A tile policy against the zero action from shares of the way along the learned segment (validation contexts).

Each seed's context is reset as an evaluation (fresh, not the training pool; ``--pooled``: one of the pool's), then the episode is started that
share of the way along the scripted expert's learned segment (``start_under_cell``) and run for up to 80 steps
with the policy's deterministic action or with no motion. The seat settings are those of
examples/tile_install.yaml. Prints the installed count per share.

    MUJOCO_GL=egl python benchmarks/tile_start_shares.py RUN/checkpoints/model_75.pt --shares 0.95 0.9
    MUJOCO_GL=egl python benchmarks/tile_start_shares.py none task.seat.max_yaw_deg=46 --slide --shares 0.65 0.8

``--returns`` adds a row with the episodes' median return under the env's reward, installed and not: put
``reward=lfd reward.translator=... task.views.render=true`` among the overrides to see what the learned reward paid
the failures. The return counts from the frame the reset shows (under the cell, before the start is moved along
the way), so with ``reward.difference=true`` it is the last frame's score less that frame's.
"""

from __future__ import annotations

import argparse

import numpy as np

from skillforge.plugins.learners.policies.policy import load_policy
from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env

SEGMENT = ["reward=tile_oracle", "task.start=under_cell", "task.release=seat", "task.seat.when=inside",
           "task.seat.miss=hold", "task.seat.max_yaw_deg=10", "task.suction.max_force=1e9", "task.max_steps=80",
           "task.actions.move_scale=0.035", "task.actions.turn_scale=0.1", "task.actions.frame=tool",
           "task.views.render=false"]


def straight_slide(task):
    """A scripted yardstick: the tool moved so that the held tile slides level and straight over its cell's centre,
    no turn; what is left of the way in from where a tile is already through the opening and level."""
    def act(obs) -> np.ndarray:
        cell, (tile_pos, _) = task.layout.cell_center(task.config), task.world.tile_pose(task.data)
        move = np.zeros(3)
        move[:2] = (cell - tile_pos)[:2]
        distance = float(np.linalg.norm(move))
        move *= min(1.0, distance / task.config.actions.move_scale) / max(distance, 1e-9)
        action = np.zeros(7, np.float32)
        action[:3] = task.controller.target_rot.T @ move  # the world-frame slide in the tool's axes
        return action
    return act


def installed(env, act, seed: int, share: float, pooled: bool = False, ends: list | None = None) -> bool:
    """Whether ``act`` installs the tile from ``share`` of the way in seed ``seed``'s context; ``ends`` collects the
    episode's last quantities (where a failure stopped), its return and the step the seat was reached at (or None)."""
    task = env.unwrapped
    paid, seated_at = 0.0, None
    obs, _ = env.reset(seed=seed, options={} if pooled else {"evaluation": True})
    if share > 0:
        start_under_cell(task, share)
        task.controller.reset(task.arm_qpos())
        obs = task.observe()
    for step in range(task.config.max_steps):
        obs, reward, terminated, truncated, info = env.step(np.asarray(act(obs), np.float32).reshape(7))
        paid += float(reward)
        if seated_at is None and info["quantities"]["seated"]:
            seated_at = step + 1
        if terminated or truncated:
            break
    if ends is not None:
        ends.append(info["quantities"] | {"return": paid, "seated_at": seated_at})
    return bool(info["success"])


def where_they_end(ends: list[dict]) -> str:
    """The failed episodes' last state: how many ended with the tile above the grid, their median offset,
    height and tilt."""
    failed = [q for q in ends if not q["success"]]
    if not failed:
        return "-"
    above = sum(bool(q["tile_above_grid"]) for q in failed)
    offset = np.median([q["tile_offset"] for q in failed]) * 1000
    tilt = np.median([q["tile_tilt_deg"] for q in failed])
    height = np.median([q["tile_height_error"] for q in failed]) * 1000
    return f"{above}/{len(failed)} above, {offset:.0f} mm off, {height:+.0f} mm high, {tilt:.0f}°"


def returns(ends: list[dict]) -> str:
    """The median return of the installed and of the failed episodes."""
    def median(group: list[dict]) -> str:
        return f"{np.median([q['return'] for q in group]):+.2f}" if group else "-"
    return f"{median([q for q in ends if q['success']])} / {median([q for q in ends if not q['success']])}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="a tile PPO checkpoint or policy file; none: the scripted rows only")
    parser.add_argument("--shares", type=float, nargs="+", default=[1.0, 0.9, 0.75, 0.5, 0.0])
    parser.add_argument("--seeds", default="30000:30006", help="validation seeds, start:stop")
    parser.add_argument("--no-zero", action="store_true", help="skip the zero action's row")
    parser.add_argument("--slide", action="store_true", help="add a scripted straight slide over the cell's row")
    parser.add_argument("--pooled", action="store_true", help="reset as training episodes do: with task.context_pool=N "
                        "each seed draws one of the pool's contexts (a policy's own training contexts)")
    parser.add_argument("--where", action="store_true", help="a row per policy saying where the failed episodes "
                        "ended: tile above the grid or not, median offset from the cell, height above its rest, tilt")
    parser.add_argument("--returns", action="store_true", help="a row per policy with the median return under the "
                        "env's reward, installed / not")
    parser.add_argument("overrides", nargs="*", help="more task overrides, as the run's (task.grid.open_beyond=true)")
    args = parser.parse_args()
    start, stop = map(int, args.seeds.split(":"))
    env = make_env("tile", *SEGMENT, *args.overrides)
    rows = {} if args.policy == "none" else {"policy": load_policy(args.policy).act}
    rows |= {} if args.no_zero else {"zero action": lambda obs: np.zeros(7, np.float32)}
    rows |= {"straight slide": straight_slide(env.unwrapped)} if args.slide else {}
    print("| | " + " | ".join(f"{s:g}" for s in args.shares) + " |")
    print("|---|" + "---|" * len(args.shares))
    for name, act in rows.items():
        ends = [[] for _ in args.shares]
        counts = [sum(installed(env, act, seed, share, args.pooled, ends[i]) for seed in range(start, stop))
                  for i, share in enumerate(args.shares)]
        print(f"| {name} | " + " | ".join(f"{c} / {stop - start}" for c in counts) + " |")
        if args.where:
            print(f"| {name}: failures end | " + " | ".join(where_they_end(e) for e in ends) + " |")
        if args.returns:
            print(f"| {name}: return, installed / not | " + " | ".join(returns(e) for e in ends) + " |")


if __name__ == "__main__":
    main()
