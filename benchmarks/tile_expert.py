"""The tile task's scripted IK expert: installation success on contexts no choice looked at.

    MUJOCO_GL=egl python benchmarks/tile_expert.py --seeds 1000:1100 [--workers 2] [overrides...]

Seeds 0-39 were the development set the expert's constants were tuned on (docs/lab/tile-expert.md); the
default seeds 1000-1099 were not looked at before the result was recorded. Prints one line per failure (its
seed, the planner's note, the final quantities) and the success rate with its Wilson 95 % interval.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import time


def wilson(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


_env = None


def _episode(args: tuple[int, tuple[str, ...]]) -> dict:
    global _env
    seed, overrides = args
    if _env is None:
        from skillforge.testing import make_env

        _env = make_env("tile", "task.views.render=false", *overrides)
    env, start = _env, time.perf_counter()
    env.reset(seed=seed)
    task = env.unwrapped
    info: dict = {}
    for _ in range(task.config.max_steps):
        _, _, terminated, truncated, info = env.step(task.expert_action())
        if terminated or truncated:
            break
    q = info.get("quantities", {})
    return {"seed": seed, "success": bool(info.get("success")), "planned": task._expert.complete,
            "note": task._expert.failed_at, "seconds": time.perf_counter() - start,
            "quantities": {k: round(v, 4) if isinstance(v, float) else v for k, v in q.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1000:1100", help="first:last (exclusive)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    first, last = (int(x) for x in args.seeds.split(":"))
    jobs = [(seed, tuple(args.overrides)) for seed in range(first, last)]
    with mp.get_context("spawn").Pool(args.workers) as pool:
        results = sorted(pool.imap_unordered(_episode, jobs), key=lambda r: r["seed"])
    for r in results:
        if not r["success"]:
            print(json.dumps(r))
    ok, planned = sum(r["success"] for r in results), sum(r["planned"] for r in results)
    lo, hi = wilson(ok, len(results))
    seconds = sorted(r["seconds"] for r in results)
    print(f"installed {ok}/{len(results)} = {ok / len(results):.1%} (95 % CI {lo:.1%}-{hi:.1%}); complete plans "
          f"{planned}/{len(results)}; median episode {seconds[len(seconds) // 2]:.1f} s (planning included)")


if __name__ == "__main__":
    main()
