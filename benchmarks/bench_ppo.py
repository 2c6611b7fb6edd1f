"""Throughput of the ppo learner on reach: vectorized env steps/s, and PPO iteration time split.

    .venv/bin/python benchmarks/bench_ppo.py envs --workers 1,2,4 --steps 300 --repeats 3
    .venv/bin/python benchmarks/bench_ppo.py ppo --threads 1,2 --iterations 6

``envs``: random actions through the training path (worker processes, TensorDict conversion),
median of the repeats. ``ppo``: the default preset with 2 workers, trace and evaluation off; the
median collection and update time of the iterations after the first, per torch thread count.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch


def bench_envs(workers: list[int], steps: int, repeats: int) -> list[dict]:
    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.policies.observations import ObservationLayout
    from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
    from skillforge.plugins.learners.policies.workers import make_vector_env

    torch.set_num_threads(1)
    registry = load_plugins().registry
    factory = EnvFactory(compose(registry, ["task=reach", "learner=ppo"]).to_dict())
    results = []
    for n in workers:
        started = time.perf_counter()
        vector = make_vector_env(factory, list(range(n)))
        envs = TrainingEnvs(vector, ObservationLayout.from_space(vector.single_observation_space),
                            seeds=list(range(n)), max_episode_length=50)
        startup = time.perf_counter() - started
        rates = []
        for _ in range(repeats):
            t = time.perf_counter()
            for _ in range(steps):
                envs.step(torch.rand(n, envs.num_actions) * 2 - 1)
            rates.append(steps * n / (time.perf_counter() - t))
        envs.close()
        results.append({"workers": n, "steps_per_s": round(statistics.median(rates)),
                        "repeats": [round(r) for r in rates], "startup_s": round(startup, 2)})
        print(json.dumps(results[-1]), flush=True)
    return results


def bench_ppo(threads: list[int], iterations: int, extra: list[str]) -> list[dict]:
    from skillforge.config import compose
    from skillforge.plugin_manager import load_plugins
    from skillforge.runner import Run

    plugins = load_plugins()
    registry = plugins.registry
    results = []
    for n in threads:
        with tempfile.TemporaryDirectory() as root:
            cfg = compose(registry, ["task=reach", "learner=ppo", "learner.num_envs=2", "learner.eval_episodes=0",
                                     f"learner.max_iterations={iterations}", f"learner.torch_threads={n}",
                                     "learner.progress=false", "trace=false", f"run.root={root}", *extra])
            run_dir = Run(cfg, plugins).execute()
            rows = [json.loads(line) for line in (Path(run_dir) / "metrics.jsonl").read_text().splitlines()]
            rows = [r for r in rows if "iteration" in r][1:]  # the first iteration pays one-off costs
        collect = statistics.median(r["collect_time_s"] for r in rows)
        learn = statistics.median(r["learn_time_s"] for r in rows)
        rate = statistics.median(r["steps_per_s"] for r in rows)
        results.append({"torch_threads": n, "collect_s": round(collect, 3), "update_s": round(learn, 3),
                        "iteration_s": round(collect + learn, 3), "steps_per_s": round(rate),
                        "learn_times": [round(r["learn_time_s"], 3) for r in rows]})
        print(json.dumps(results[-1]), flush=True)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    envs = sub.add_parser("envs")
    envs.add_argument("--workers", default="1,2,4")
    envs.add_argument("--steps", type=int, default=300)
    envs.add_argument("--repeats", type=int, default=3)
    ppo = sub.add_parser("ppo")
    ppo.add_argument("--threads", default="1,2")
    ppo.add_argument("--iterations", type=int, default=6)
    ppo.add_argument("overrides", nargs="*", help="extra key=value overrides (e.g. learner.algorithm.gamma=0.993)")
    args = parser.parse_args()
    if args.what == "envs":
        bench_envs([int(x) for x in args.workers.split(",")], args.steps, args.repeats)
    else:
        bench_ppo([int(x) for x in args.threads.split(",")], args.iterations, args.overrides)


if __name__ == "__main__":
    main()
