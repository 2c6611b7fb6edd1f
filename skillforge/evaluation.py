"""``skillforge eval``: seeded trials of a policy per evaluation case, in worker processes, with a table.

The task says what the cases are (``skillforge.capabilities.EvaluationCases``: grasp gives one per
object of its set, grouped by category); a task without them is one case, ``all``. Trial ``t`` of
every case resets with seed ``seed + t`` and the case's options, so policies compared on the same
config see the same initial scenes. The first ``record`` trials of each case run in this process and
are traced to ``trace.rrd``; the rest run in ``workers`` spawned processes, with no reward plugin: a trial
reads the task's success flag alone, and a reward learned from video would load its translator in every
worker and translate its demonstrations into every trial's context for nothing.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium
import numpy as np
from tqdm import tqdm

from skillforge.capabilities import EvalCase, EvalPlan, EvaluationCases
from skillforge.env_factory import EnvFactory
from skillforge.errors import ConfigError
from skillforge.eval_report import bar_chart, markdown_table, summarize_outcomes
from skillforge.fields import valid
from skillforge.runs import RunContext, TraceConfig, create_run_dir

if TYPE_CHECKING:
    from skillforge.plugin_manager import Plugins

ONE_CASE = EvalPlan(cases=(EvalCase(name="all", group="all"),))


@dataclass(kw_only=True)
class EvalConfig:
    trials: int = field(default=100, metadata=valid("trials per evaluation case (grasp: per object)", at_least=1))
    workers: int = field(default=2, metadata=valid("worker processes (0: all in this process)", at_least=0))
    record: int = field(default=1, metadata=valid("trials per case traced to trace.rrd", at_least=0))
    baseline: bool = field(default=True, metadata={"help": "also evaluate a random policy on the same seeds"})
    seed: int = field(default=10_000, metadata=valid("seed of trial 0; trial t uses seed + t", at_least=0))
    root: str = field(default="runs", metadata={"help": "folder that holds evaluation directories"})
    device: str = field(default="cpu", metadata={"help": "torch device for the policy"})
    contexts: int = field(default=20, metadata=valid("held-out contexts, for a source that evaluates itself on "
                                                     "contexts rather than trials (a context translator)", at_least=1))


@runtime_checkable
class EvaluatesItself(Protocol):
    """What a plugin may load for ``skillforge eval`` instead of a policy: a model that is judged its own way
    (a context translator is scored on held-out contexts, not by acting). ``config`` is its training run's."""

    config: dict[str, Any] | None

    def evaluate(self, factory: EnvFactory, cfg: EvalConfig, *, progress: bool = True) -> tuple[dict[str, Any], Path]:
        """Evaluate on ``factory``'s task; returns the result and the new directory that holds it."""
        ...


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


def load_policy(source: str, plugins: Plugins, env: gymnasium.Env | None = None, device: str = "cpu",
                seed: int = 0):
    """``random`` (needs ``env`` for its action space) or whatever a plugin's ``skillforge_load_policy`` accepts."""
    if source == "random":
        if env is None:
            raise ConfigError("the random policy needs the task's env for its action space")
        return RandomPolicy(env.action_space, seed)
    policy = plugins.load_policy(source, device)
    if policy is None:
        raise ConfigError(f"no plugin can load a policy from '{source}'; pass a run directory, a checkpoint .pt, "
                          "pretrained:NAME or random")
    return policy


def evaluation_plan(env: gymnasium.Env) -> EvalPlan:
    """The task's cases, or one case for a task that declares none."""
    task = env.unwrapped
    return task.evaluation_cases() if isinstance(task, EvaluationCases) else ONE_CASE


def _batch(obs: Any) -> Any:
    return {k: v[None] for k, v in obs.items()} if isinstance(obs, dict) else obs[None]


def run_trial(env: gymnasium.Env, policy, seed: int, case: EvalCase) -> bool:
    if isinstance(policy, RandomPolicy):
        policy.reset(seed)
    obs, _ = env.reset(seed=seed, options=dict(case.options))
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(_batch(obs))[0])
        if terminated or truncated:
            return bool(info.get("success", False))


# ---- worker processes -------------------------------------------------------------------------
_worker: dict[str, Any] = {}
Job = tuple[str, int, int]  # (policy source, case index, seed)


def _init_worker(factory: EnvFactory, sources: list[str], device: str) -> None:
    import torch

    torch.set_num_threads(1)  # the software renderer needs the core more than a batch-1 forward pass
    env = factory(0)
    plugins = factory.loaded_plugins()
    _worker.update(env=env, cases=evaluation_plan(env).cases,
                   policies={s: load_policy(s, plugins, env, device) for s in sources})


def _run_job(job: Job) -> tuple[Job, bool]:
    source, case, seed = job
    return job, run_trial(_worker["env"], _worker["policies"][source], seed, _worker["cases"][case])


def evaluate(source: str, factory: EnvFactory, cfg: EvalConfig, *, plugins: Plugins, policy=None,
             progress: bool = True) -> tuple[dict[str, Any], Path]:
    """Evaluate ``source`` (and the random baseline) on every case of the task; returns the result and its dir.
    Only the traced trials build the run's reward plugin (the recording plots it); the others read success alone
    (``EnvFactory.success_only``)."""
    bare = factory.success_only()
    env = factory(0) if cfg.record else bare(0)
    plan = evaluation_plan(env)
    sources = [source] + (["random"] if cfg.baseline and source != "random" else [])
    policies = {s: (policy if s == source and policy is not None else load_policy(s, plugins, env, cfg.device))
                for s in sources}
    task_name = factory.config["select"]["task"]
    out = create_run_dir(Path(cfg.root), f"eval-{task_name}", source.replace("/", "_").replace(":", "-")[-40:])
    jobs: list[Job] = [(s, c, cfg.seed + t) for s in sources for c in range(len(plan.cases)) for t in range(cfg.trials)]
    traced = [j for j in jobs if j[0] == source and j[2] - cfg.seed < cfg.record]
    traced_set = set(traced)
    rest = [j for j in jobs if j not in traced_set]
    by_trial: dict[str, list[dict[int, bool]]] = {s: [{} for _ in plan.cases] for s in sources}
    started = time.perf_counter()
    if progress:  # what is about to run, before the bar: a policy's own training family can be hundreds of cases
        print(what_runs(plan, cfg, len(sources)), file=sys.stderr)
    bar = tqdm(total=len(jobs), desc="trials", unit="trial", disable=not progress)

    def record(job: Job, ok: bool) -> None:
        by_trial[job[0]][job[1]][job[2] - cfg.seed] = ok  # workers finish in any order: kept by trial
        bar.update()

    run = RunContext(run_dir=out, config=factory.config, trace=TraceConfig(enabled=bool(traced)))
    tracer = _run_traced(traced, env, policies, plan, run, plugins, record, cfg)
    try:
        if cfg.workers > 0 and rest:
            ctx = mp.get_context("spawn")  # never fork a process that holds a GL context and torch threads
            with ctx.Pool(cfg.workers, initializer=_init_worker, initargs=(bare, sources, cfg.device)) as pool:
                for job, ok in pool.imap_unordered(_run_job, rest, chunksize=4):
                    record(job, ok)
        elif rest:
            rest_env = bare(0) if cfg.record else env
            try:
                for job in rest:
                    record(job, run_trial(rest_env, policies[job[0]], job[2], plan.cases[job[1]]))
            finally:
                if rest_env is not env:
                    rest_env.close()
    except BaseException:
        if tracer is not None:
            tracer.close()
        raise
    bar.close()
    env.close()
    outcomes = {s: [[cases[t] for t in sorted(cases)] for cases in per_case] for s, per_case in by_trial.items()}

    def table(per_case: list[list[bool]]) -> dict[str, Any]:
        return summarize_outcomes({c.name: results for c, results in zip(plan.cases, per_case, strict=True)},
                                  {c.name: c.group for c in plan.cases}, plan.case_kind, plan.group_kind)

    result = {"source": source, "task": task_name, "cases": plan.description or "-", "case_kind": plan.case_kind,
              "group_kind": plan.group_kind, "trials": cfg.trials, "seed": cfg.seed, **table(outcomes[source])}
    if "random" in outcomes and source != "random":
        result["random_baseline"] = table(outcomes["random"])
    result["trials_by_case"] = {c.name: outcomes[source][k] for k, c in enumerate(plan.cases)}  # trial t: seed + t
    result["wall_time_s"] = round(time.perf_counter() - started, 2)
    result["eval_dir"] = str(out)
    if tracer is not None:  # the recording ends with the whole table, of every trial, not only the recorded ones
        result["recording"] = str(run.trace_path)
        result["recorded_trials"] = len(traced)
        tracer.close_with(run, {"success_rate": result.get("success_rate"), "trials": cfg.trials,
                                "table_markdown": markdown_table(result, plan.case_kind, plan.group_kind)})
    (out / "eval.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "eval.md").write_text(markdown_table(result, plan.case_kind, plan.group_kind))
    bar_chart(result, out / "eval.png", plan.case_kind)
    return result, out


def what_runs(plan: EvalPlan, cfg: EvalConfig, policies: int) -> str:
    """One line: the cases, trials and episodes an evaluation is about to run, and how to run fewer."""
    cases = len(plan.cases)
    line = (f"evaluating {plan.description or 'the task'}: {cases} {plan.case_kind}{'s' if cases != 1 else ''} x "
            f"{cfg.trials} trials{' x 2 (the random policy beside)' if policies > 1 else ''} = "
            f"{cases * cfg.trials * policies} episodes")
    if cases * cfg.trials * policies > 5000:
        line += " (fewer: trials=N, baseline=false" + (", task.objects=SET" if plan.case_kind == "object" else "") + ")"
    return line


def _run_traced(jobs: list[Job], env, policies, plan: EvalPlan, run: RunContext, plugins: Plugins, record,
                cfg: EvalConfig) -> _EvalTracer | None:
    """Run the first ``record`` trials of each case in this process, traced to ``trace.rrd``; the recording stays
    open for the table (:meth:`_EvalTracer.close_with`)."""
    if not jobs:
        return None
    from skillforge.tracing.rerun_tracer import RerunTracer
    from skillforge.tracing.traced_env import TracedEnv

    tracer = RerunTracer()
    run.hooks = plugins.hooks
    traced_env = TracedEnv(env, run)
    handle = _EvalTracer(tracer, plugins, f"eval-tracer-{id(tracer)}")
    try:
        run.hooks.run_start(run)
        total = len(plan.cases) * cfg.trials
        tracer.log_text("events", f"recorded: the first {cfg.record} trial(s) of each of the {len(plan.cases)} "
                                  f"{plan.case_kind}s, {len(jobs)} of the policy's {total} trials (the random "
                                  "baseline's none); the table at the end covers all of them")
        for job in jobs:
            source, case_index, seed = job
            case = plan.cases[case_index]
            traced_env.episode_label = f"{plan.case_kind} {case.name} ({plan.group_kind} {case.group}), seed {seed}"
            record(job, run_trial(traced_env, policies[source], seed, case))
    except BaseException:
        handle.close()
        raise
    return handle


class _EvalTracer:
    """The evaluation's tracer, registered until the table is in the recording."""

    def __init__(self, tracer, plugins: Plugins, name: str) -> None:
        self.tracer, self.plugins, self.name = tracer, plugins, name
        plugins.manager.register(tracer, name=name)

    def close_with(self, run: RunContext, summary: dict[str, Any]) -> None:
        try:
            run.hooks.run_end(run, summary)
        finally:
            self.close()

    def close(self) -> None:
        self.tracer.close()
        if self.plugins.manager.is_registered(self.tracer):
            self.plugins.manager.unregister(self.tracer)
