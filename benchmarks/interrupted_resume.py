"""A PPO run stopped at random moments and resumed each time ends where an uninterrupted one does.

Runs ``skillforge run ARGS learner.max_iterations=N`` once straight, then once more with SIGINT sent at
``--interrupts`` random moments (within an iteration after a random one of the N, spread over the whole run),
each time going on with the command the interrupted run printed (``--together``: both runs at once). Compares the two final actors tensor by tensor and the metrics of every iteration.

    MUJOCO_GL=egl python benchmarks/interrupted_resume.py --iterations 40 --interrupts 5 [--seed 0] [-- ARGS...]

The default ARGS are PPO on reach with a small rollout; pass others after ``--`` (e.g. task=grasp
learner=ppo ...). Prints one JSON line: identical or not, the number of interrupts that landed, the wall times.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT = ["task=reach", "learner=ppo", "learner.rollout_steps=256", "learner.eval_episodes=0",
           "learner.save_every=1000", "learner.progress=false", "trace=false", "task.max_steps=20"]
KEYS = ("steps", "episodes", "success_rate", "mean_reward", "mean_episode_length", "losses", "action_std")


def cli(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "skillforge.cli", "run", *args]


def rows(run_dir: Path) -> list[dict]:
    lines = (run_dir / "metrics.jsonl").read_text().splitlines()
    return [{k: r.get(k) for k in KEYS} | {"iteration": r["iteration"]} for r in map(json.loads, lines)
            if "iteration" in r]


def newest(root: Path) -> Path:
    return max(root.glob("*/*/metrics.jsonl"), key=lambda p: p.stat().st_mtime).parent


def pieces_done(root: Path, finished: list[Path]) -> int:
    """Iterations done so far by the interrupted chain: its finished pieces and the one running."""
    running = [len(rows(p.parent)) for p in root.glob("*/*/metrics.jsonl") if p.parent not in finished]
    return sum(len(rows(r)) for r in finished) + max(running, default=0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=40)
    parser.add_argument("--interrupts", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0, help="of the moments the interrupts land at")
    parser.add_argument("--together", action="store_true",
                        help="run the uninterrupted run at the same time as the interrupted one (each gets about "
                             "half the machine) instead of before it")
    parser.add_argument("args", nargs="*", help="run overrides (default: PPO on reach, small rollouts)")
    options = parser.parse_args()
    import torch

    args = (options.args or DEFAULT) + [f"learner.max_iterations={options.iterations}", "seed=3"]
    root = Path(tempfile.mkdtemp(prefix="interrupted-resume-"))
    started = time.perf_counter()
    straight_proc = subprocess.Popen(cli([*args, f"run.root={root / 'straight'}"]), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
    if not options.together:
        straight_proc.wait()
    straight_s = time.perf_counter() - started

    rng = random.Random(options.seed)
    # the moments: after random iterations spread over the whole run, a random share of an iteration later
    moments = sorted(rng.sample(range(1, options.iterations - 1), min(options.interrupts, options.iterations - 2)))
    command, landed, runs = cli([*args, f"run.root={root / 'stopped'}"]), 0, []
    stopped_started = time.perf_counter()
    for k in range(len(moments) + 1):
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        if k < len(moments):
            piece_started, begun = time.monotonic(), pieces_done(root / "stopped", runs)
            while proc.poll() is None and pieces_done(root / "stopped", runs) < moments[k]:
                time.sleep(0.5)
            done = max(1, pieces_done(root / "stopped", runs) - begun)
            time.sleep(rng.uniform(0.0, (time.monotonic() - piece_started) / done))  # within the next iteration
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
                landed += 1
        _, err = proc.communicate()
        runs.append(newest(root / "stopped"))
        resume = re.search(r"continue with: (.*)$", err.strip().splitlines()[-1] if err.strip() else "")
        if proc.returncode == 0 or resume is None:
            break
        command = [sys.executable, "-m", "skillforge.cli", *shlex.split(resume.group(1))[1:], *args,
                   f"run.root={root / 'stopped'}"]
    stopped_s = time.perf_counter() - stopped_started
    if options.together:
        straight_proc.wait()
        straight_s = time.perf_counter() - started
    if straight_proc.returncode != 0:
        raise SystemExit(f"the uninterrupted run failed (exit {straight_proc.returncode}); run it alone to see why")
    straight = newest(root / "straight")

    pieced = [r for run in runs for r in rows(run)]
    a = torch.load(straight / "checkpoints" / "latest.pt", weights_only=True)["actor_state_dict"]
    b = torch.load(runs[-1] / "checkpoints" / "latest.pt", weights_only=True)["actor_state_dict"]
    same_weights = a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    print(json.dumps({"iterations": options.iterations, "interrupts_landed": landed, "at_iterations": moments,
                      "runs": len(runs), "same_metrics": pieced == rows(straight), "same_weights": bool(same_weights),
                      "straight_s": round(straight_s, 1), "interrupted_s": round(stopped_s, 1), "root": str(root)}))


if __name__ == "__main__":
    main()
