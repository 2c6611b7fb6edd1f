"""Where a grasp policy misses: per object, its position and yaw error at the close, against the expert.

For each object of the set (each alone in the tray, the same seeded trials as ``skillforge eval``),
the policy plays the episode; the expert's grasp pose (``expert.choose_grasp``, read from the
simulator) is taken before the last step and compared with where the policy closed the jaw (the
controller's target after it: the close and lift do not move it in x, y or yaw). Prints per object
the success rate and the median position (cm; also split along the jaw's axis and across it, the way the
jaw closes) and yaw (deg, the jaw being symmetric) errors, split by success and failure. Run:

    python benchmarks/grasp_errors.py pretrained:grasp [--trials 20] [--objects tools] [--expert-last K] [--json]

``--expert-last K`` hands the last K steps before the close to the expert: whether a policy that fails
got near enough for the expert to finish, i.e. whether only its last moves lack precision.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def measure(source: str, objects: str, trials: int, seed: int, expert_last: int = 0) -> dict[str, dict]:
    """``expert_last=K``: the expert plays each episode's last K steps (those before the close, which comes at
    the bottom of the descent or at the last step)."""
    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.evaluation import load_policy
    from skillforge.plugin_manager import load_plugins
    from skillforge.tasks.grasp.expert import choose_grasp, turn_needed

    plugins = load_plugins()
    policy = load_policy(source, plugins)
    resolved = compose(plugins.registry, [f"task.objects={objects}"], base_config=policy.config, need_learner=False)
    env = EnvFactory(resolved.to_dict(), plugins=plugins)(0)
    task = env.unwrapped
    if expert_last and not task.config.actions.auto_descend:
        raise SystemExit("--expert-last counts the descents before the close: it needs task.actions.auto_descend=true")
    results: dict[str, dict] = {}
    for name in task.source.targets.names():
        rows = []
        for trial in range(trials):
            obs, _ = env.reset(seed=seed + trial, options={"objects": [name], "distractors": 0})
            while True:
                pose = choose_grasp(task)
                if task.steps_until_close() <= expert_last:  # this step is one of the last expert_last
                    action = np.asarray(task.expert_action(), np.float32)
                else:
                    action = policy.act({k: v[None] for k, v in obs.items()})[0]
                obs, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            target = task.controller
            if pose is None:
                continue
            offset = 100 * (np.asarray(target.target_pos[:2]) - pose.xy)
            axis = np.array([np.cos(pose.yaw), np.sin(pose.yaw)])  # the jaw's axis at the expert's grasp
            rows.append((bool(info.get("success")), float(np.linalg.norm(offset)),
                         abs(np.degrees(turn_needed(pose.yaw, target.target_yaw))),
                         abs(float(offset @ axis)), abs(float(offset @ np.array([-axis[1], axis[0]])))))
        ok = np.array([r[0] for r in rows], bool)
        position, yaw = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
        along, across = np.array([r[3] for r in rows]), np.array([r[4] for r in rows])

        def median(values: np.ndarray, where: np.ndarray) -> float | None:
            return round(float(np.median(values[where])), 1) if where.any() else None

        results[name] = {"trials": len(rows), "success_rate": round(float(ok.mean()), 3) if len(ok) else None,
                         "position_cm": {"success": median(position, ok), "failure": median(position, ~ok)},
                         "yaw_deg": {"success": median(yaw, ok), "failure": median(yaw, ~ok)},
                         # the position error split along the jaw's axis and across it (the way it closes)
                         "along_cm": {"success": median(along, ok), "failure": median(along, ~ok)},
                         "across_cm": {"success": median(across, ok), "failure": median(across, ~ok)}}
    env.close()
    return results


def _cell(value: float | None) -> str:
    """A median for the table; none where a tool had no successes (or no failures) to take it of."""
    return "–" if value is None else str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", help="run directory, checkpoint or pretrained:NAME")
    parser.add_argument("--objects", default="tools")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=10_000, help="the first trial's seed (skillforge eval's seed=)")
    parser.add_argument("--expert-last", type=int, default=0, metavar="K",
                        help="the expert plays the last K steps before the close (0: the policy plays all)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = measure(args.source, args.objects, args.trials, args.seed, args.expert_last)
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print("| object | success | position error, cm (success / failure) | along the jaw, cm | across the jaw, cm "
          "| yaw error, deg (success / failure) |")
    print("|---|---|---|---|---|---|")
    for name, r in results.items():
        pair = " | ".join(f"{_cell(r[key]['success'])} / {_cell(r[key]['failure'])}"
                          for key in ("position_cm", "along_cm", "across_cm", "yaw_deg"))
        print(f"| {name} | {r['success_rate']:.0%} of {r['trials']} | {pair} |")


if __name__ == "__main__":
    main()
