"""``skillforge eval``: seeded trials of a policy per object, in worker processes, with a table.

Each trial resets one env with exactly one named object (plus ``task.distractors`` random ones) and
counts once. Trial ``t`` of every object uses seed ``seed + t``, so policies compared on the same
config see the same initial scenes. The first ``record`` trials of each object run in this process
and are traced to ``trace.rrd``; the rest run in ``workers`` spawned processes.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from tqdm import tqdm

from skillforge.env_factory import EnvFactory
from skillforge.errors import ConfigError
from skillforge.eval_report import bar_chart, markdown_table, summarize_outcomes
from skillforge.runs import RunContext, TraceConfig, create_run_dir


@dataclass(kw_only=True)
class EvalConfig:
    trials: int = field(default=100, metadata={"help": "trials per object"})
    workers: int = field(default=2, metadata={"help": "worker processes (0: all in this process)"})
    record: int = field(default=1, metadata={"help": "trials per object traced to trace.rrd"})
    baseline: bool = field(default=True, metadata={"help": "also evaluate a random policy on the same seeds"})
    seed: int = field(default=10_000, metadata={"help": "seed of trial 0; trial t uses seed + t"})
    root: str = field(default="runs", metadata={"help": "folder that holds evaluation directories"})
    device: str = field(default="cpu", metadata={"help": "torch device for the policy"})


class RandomPolicy:
    """Uniform random actions: the baseline every table is read against."""

    config = None

    def __init__(self, action_space: gymnasium.spaces.Box, seed: int = 0) -> None:
        self.space = action_space
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int) -> None:
        """Reseed per trial, so a trial's actions do not depend on which process ran it."""
        self.rng = np.random.default_rng(seed)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        batch = len(next(iter(obs.values()))) if isinstance(obs, dict) else len(obs)
        return self.rng.uniform(self.space.low, self.space.high, (batch, *self.space.shape)).astype(np.float32)


def load_policy(source: str, env: gymnasium.Env | None, device: str = "cpu", seed: int = 0):
    """``random`` (needs ``env`` for its action space) or whatever a plugin's ``skillforge_load_policy`` accepts."""
    if source == "random":
        return RandomPolicy(env.action_space, seed)
    from skillforge.plugin_manager import default_registry

    pm, _ = default_registry()
    policy = pm.hook.skillforge_load_policy(source=source, device=device)
    if policy is None:
        raise ConfigError(f"no plugin can load a policy from '{source}'; pass a run directory, a checkpoint .pt, "
                          "pretrained:NAME or random")
    return policy


def _batch(obs: Any) -> Any:
    return {k: v[None] for k, v in obs.items()} if isinstance(obs, dict) else obs[None]


def run_trial(env: gymnasium.Env, policy, seed: int, options: dict[str, Any]) -> bool:
    if hasattr(policy, "reset"):
        policy.reset(seed)
    obs, _ = env.reset(seed=seed, options=options)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(_batch(obs))[0])
        if terminated or truncated:
            return bool(info.get("success", False))


def trial_options(obj: str | None, distractors: int) -> dict[str, Any]:
    return {} if obj is None else {"objects": [obj], "distractors": distractors}


# ---- worker processes -------------------------------------------------------------------------
_worker: dict[str, Any] = {}


def _init_worker(factory: EnvFactory, sources: list[str], device: str, distractors: int) -> None:
    import torch

    torch.set_num_threads(1)  # the software renderer needs the core more than a batch-1 forward pass
    env = factory(0)
    _worker.update(env=env, distractors=distractors, policies={s: load_policy(s, env, device) for s in sources})


def _run_job(job: tuple[str, str | None, int]) -> tuple[str, str | None, int, bool]:
    source, obj, seed = job
    ok = run_trial(_worker["env"], _worker["policies"][source], seed, trial_options(obj, _worker["distractors"]))
    return source, obj, seed, ok


def evaluate(source: str, factory: EnvFactory, cfg: EvalConfig, *, distractors: int = 0, pm=None,
             policy=None, progress: bool = True) -> tuple[dict[str, Any], Path]:
    """Evaluate ``source`` (and the random baseline) on every object of the task's set; returns result and dir."""
    env = factory(0)
    object_set = getattr(env.unwrapped, "object_set", None)
    objects: list[str | None] = list(object_set.names()) if object_set is not None else [None]
    categories = {n: object_set.get(n).category for n in objects} if object_set is not None else {}
    sources = [source] + (["random"] if cfg.baseline and source != "random" else [])
    policies = {s: (policy if s == source and policy is not None else load_policy(s, env, cfg.device))
                for s in sources}
    task_name = factory.config["select"]["task"]
    out = create_run_dir(Path(cfg.root), f"eval-{task_name}", source.replace("/", "_").replace(":", "-")[-40:])
    jobs = [(s, obj, cfg.seed + t) for s in sources for obj in objects for t in range(cfg.trials)]
    traced = [j for j in jobs if j[0] == source and j[2] - cfg.seed < cfg.record]
    traced_set = set(traced)
    rest = [j for j in jobs if j not in traced_set]
    outcomes: dict[str, dict[str, list[bool]]] = {s: {str(o): [] for o in objects} for s in sources}
    started = time.perf_counter()
    bar = tqdm(total=len(jobs), desc="trials", unit="trial", disable=not progress)

    def record(job: tuple[str, str | None, int], ok: bool) -> None:
        outcomes[job[0]][str(job[1])].append(ok)
        bar.update()

    run = RunContext(run_dir=out, config=factory.config, trace=TraceConfig(enabled=bool(traced and pm)))
    _run_traced(traced, env, policies, distractors, run, pm, record)
    if cfg.workers > 0 and rest:
        ctx = mp.get_context("spawn")  # never fork a process that holds a GL context and torch threads
        with ctx.Pool(cfg.workers, initializer=_init_worker, initargs=(factory, sources, cfg.device, distractors)) as pool:
            for s, obj, seed, ok in pool.imap_unordered(_run_job, rest, chunksize=4):
                record((s, obj, seed), ok)
    else:
        for job in rest:
            record(job, run_trial(env, policies[job[0]], job[2], trial_options(job[1], distractors)))
    bar.close()
    env.close()
    label = {str(o): (o if o is not None else "all") for o in objects}
    result = {"source": source, "task": task_name, "objects": factory.config.get("task", {}).get("objects", "-"),
              "distractors": distractors, "trials": cfg.trials, "seed": cfg.seed,
              **summarize_outcomes({label[k]: v for k, v in outcomes[source].items()}, categories)}
    if "random" in outcomes and source != "random":
        result["random_baseline"] = summarize_outcomes({label[k]: v for k, v in outcomes["random"].items()},
                                                       categories)
    result["wall_time_s"] = round(time.perf_counter() - started, 2)
    result["eval_dir"] = str(out)
    (out / "eval.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "eval.md").write_text(markdown_table(result))
    bar_chart(result, out / "eval.png")
    return result, out


def _run_traced(jobs, env, policies, distractors: int, run: RunContext, pm, record) -> None:
    """Run the first trials of each object in this process, traced to ``trace.rrd`` when a plugin manager is given."""
    if not jobs:
        return
    if pm is None:
        for job in jobs:
            record(job, run_trial(env, policies[job[0]], job[2], trial_options(job[1], distractors)))
        return
    from skillforge.tracing.rerun_tracer import RerunTracer
    from skillforge.tracing.traced_env import TracedEnv

    tracer = RerunTracer()
    pm.register(tracer, name=f"eval-tracer-{id(tracer)}")
    run.hook = pm.hook
    traced_env = TracedEnv(env, run)
    try:
        run.emit("run_start")
        for job in jobs:
            record(job, run_trial(traced_env, policies[job[0]], job[2], trial_options(job[1], distractors)))
    finally:
        run.emit("run_end", summary={})
        pm.unregister(tracer)
        run.hook = None
