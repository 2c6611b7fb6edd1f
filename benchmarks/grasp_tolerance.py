"""How precisely must each object be grasped? The scripted grasp, moved off the expert's pose, lifts it how often.

For each object of the set (alone in the tray, the seeded trials of ``skillforge eval``), the expert's
grasp pose (``expert.choose_grasp``) is taken at reset and the scripted grasp servos to it moved by a
fixed offset: along the jaw's axis (the object's long axis there), across it (the direction the jaw
closes) or turned in yaw. Prints the share of trials that still lift, per object and offset: what a
learned policy's error at the close may be before it fails (compare ``grasp_errors.py``). Run:

    python benchmarks/grasp_tolerance.py [--objects tools] [--trials 10] [--set task.KEY=VALUE] [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

OFFSETS = (  # (along m, across m, yaw deg)
    (0.0, 0.0, 0.0), (0.01, 0.0, 0.0), (-0.01, 0.0, 0.0), (0.02, 0.0, 0.0), (-0.02, 0.0, 0.0),
    (0.0, 0.01, 0.0), (0.0, -0.01, 0.0), (0.0, 0.02, 0.0), (0.0, -0.02, 0.0),
    (0.0, 0.0, 10.0), (0.0, 0.0, -10.0), (0.0, 0.0, 20.0), (0.0, 0.0, -20.0), (0.0, 0.0, 30.0), (0.0, 0.0, -30.0),
)


def label(offset: tuple[float, float, float]) -> str:
    along, across, yaw = offset
    if along:
        return f"along {100 * along:+.0f} cm"
    if across:
        return f"across {100 * across:+.0f} cm"
    return f"yaw {yaw:+.0f}°" if yaw else "expert's pose"


def measure(objects: str, trials: int, seed: int, overrides: tuple[str, ...] = ()) -> dict[str, dict[str, float]]:
    from grasp_bench import expert_env

    from skillforge.tasks.grasp.expert import choose_grasp, scripted_grasp



    env = expert_env(objects, overrides=overrides)
    task = env.unwrapped
    results: dict[str, dict[str, float]] = {}
    for name in task.source.targets.names():
        results[name] = {}
        for offset in OFFSETS:
            lifted = 0
            for trial in range(trials):
                env.reset(seed=seed + trial, options={"objects": [name], "distractors": 0})
                pose = choose_grasp(task)
                if pose is None:
                    continue
                axis = np.array([np.cos(pose.yaw), np.sin(pose.yaw)])
                across = np.array([-axis[1], axis[0]])
                xy = pose.xy + offset[0] * axis + offset[1] * across
                lifted += bool(scripted_grasp(task, xy=xy, yaw=pose.yaw + np.radians(offset[2])).get("success"))
            results[name][label(offset)] = lifted / trials
    env.close()
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="tools")
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--seed", type=int, default=10_000, help="the first trial's seed (skillforge eval's seed=)")
    parser.add_argument("--set", action="append", default=[], metavar="task.KEY=VALUE",
                        help="a task setting, e.g. task.actions.grasp_height=0.015 (repeatable)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = measure(args.objects, args.trials, args.seed, tuple(args.set))
    if args.json:
        print(json.dumps(results, indent=2))
        return
    columns = [label(offset) for offset in OFFSETS]
    print("| object | " + " | ".join(columns) + " |")
    print("|---|" + "---|" * len(columns))
    for name, row in results.items():
        print(f"| {name} | " + " | ".join(f"{row[c]:.0%}" for c in columns) + " |")


if __name__ == "__main__":
    main()
