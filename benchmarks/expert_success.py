"""What the grasp task's scripted expert (it reads the simulator) scores on an object set: the ceiling a student imitates.

Episodes seeded from ``--seed``, one object from the set alone in the tray unless ``--objects-per-tray``
says otherwise, the expert's closed-loop actions (``expert.scripted_grasp``), no rendering. Prints the
successes and the failures per procedural family (or per object name for other sets). Run:

    python benchmarks/expert_success.py [--objects random] [--episodes 200] [--set task.KEY=VALUE] [--json]
"""

from __future__ import annotations

import argparse
import collections
import json


def measure(objects: str, episodes: int, seed: int, per_tray: int, overrides: tuple[str, ...] = ()) -> dict:
    from grasp_bench import expert_env

    from skillforge.tasks.grasp.expert import scripted_grasp

    env = expert_env(objects, per_tray, overrides)
    task = env.unwrapped
    successes, failures = 0, collections.Counter()
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        if scripted_grasp(task).get("success"):
            successes += 1
            continue
        target = task.slots.objects[task.target_slots[0]]
        failures[target.description.split(" (")[0] if target.category == "random" else target.name] += 1
    env.close()
    return {"objects": objects, "episodes": episodes, "successes": successes,
            "success_rate": successes / episodes, "failures": dict(failures.most_common())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="random")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=5000)
    parser.add_argument("--objects-per-tray", type=int, default=1)
    parser.add_argument("--set", action="append", default=[], metavar="task.KEY=VALUE",
                        help="a task setting, e.g. task.expert.grasp_slack=1 (repeatable)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    result = measure(args.objects, args.episodes, args.seed, args.objects_per_tray, tuple(args.set))
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{result['objects']}: {result['successes']} of {result['episodes']} episodes "
          f"({result['success_rate']:.1%}); failures: {result['failures']}")


if __name__ == "__main__":
    main()
