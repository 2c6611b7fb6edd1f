"""What tracing a run to Rerun costs: the same run with the tracer on and off, alternated, medians and their ratio.

    MUJOCO_GL=egl python benchmarks/trace_cost.py [--repeats 5] [--episodes 20] [-- task=grasp learner=scripted]

Each repeat runs the CLI in a fresh process twice (traced, then ``trace=false``), in alternating order, and times
the whole command; prints one JSON row with both medians and the traced/untraced ratio. The issue's budget is a
ratio of at most 1.15.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "skillforge.cli", *argv], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("run", nargs="*", default=["task=grasp", "learner=scripted"])
    args = parser.parse_args()
    times: dict[str, list[float]] = {"traced": [], "untraced": []}
    with tempfile.TemporaryDirectory() as root:
        base = ["run", *args.run, f"run.episodes={args.episodes}", f"run.root={root}"]
        for k in range(args.repeats):
            order = (("traced", []), ("untraced", ["trace=false"]))
            for name, extra in order if k % 2 == 0 else order[::-1]:
                times[name].append(timed([*base, *extra]))
    traced, untraced = statistics.median(times["traced"]), statistics.median(times["untraced"])
    print(json.dumps({"run": " ".join(args.run), "episodes": args.episodes, "repeats": args.repeats,
                      "traced_s": round(traced, 2), "untraced_s": round(untraced, 2),
                      "ratio": round(traced / untraced, 3), "all_s": {k: [round(v, 2) for v in vs] for k, vs in times.items()}}))


if __name__ == "__main__":
    main()
