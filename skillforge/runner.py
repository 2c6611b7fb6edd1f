"""Executing a resolved config: components built, run directory written, learner run, trace closed.

Everything that can fail on bad input (robot, reward, env, learner) is built before the run
directory exists, so a mistake costs no directory and no data.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from skillforge.config import ResolvedConfig
from skillforge.env_factory import EnvFactory, build_env
from skillforge.errors import Interrupted
from skillforge.learner import LearnerContext, PreparesBeforeRun
from skillforge.plugin_manager import Plugins
from skillforge.provenance import provenance
from skillforge.runs import RunContext, create_run_dir
from skillforge.tracing.traced_env import TracedEnv


def write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file and rename, so a crash never leaves half a file."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class Run:
    """One run of a resolved config, built eagerly and executed once."""

    def __init__(self, resolved: ResolvedConfig, plugins: Plugins) -> None:
        self.resolved = resolved
        self.plugins = plugins
        self.env_factory = EnvFactory(resolved.to_dict(), plugins=plugins)
        self._first_env = build_env(resolved)
        self.learner = resolved.specs["learner"].factory(resolved.learner)
        if isinstance(self.learner, PreparesBeforeRun):
            self.learner.prepare(plugins, self._first_env)

    def _env_for(self, index: int):
        return self._first_env if index == 0 else self.env_factory(index)

    def execute(self, root: Path | None = None) -> Path | None:
        """Run to the end; returns the run directory, which holds the summary even after a failure.

        Under torchrun only rank 0 owns a run directory; the other ranks run the same learner, write
        nothing and return None.
        """
        if process_rank() != 0:
            self._execute_follower()
            return None
        sel = self.resolved.selection
        run_dir = create_run_dir(Path(root or self.resolved.run.root), sel["task"], sel["learner"])
        write_atomic(run_dir / "config.yaml", self.resolved.to_yaml())  # with the seed: what repeats the run
        write_atomic(run_dir / "provenance.json", json.dumps({**provenance(), "argv": sys.argv}, indent=2) + "\n")
        trace = self.resolved.trace
        run = RunContext(run_dir=run_dir, config=self.resolved.to_dict(), trace=trace, hooks=self.plugins.hooks)
        tracer = None
        if trace.enabled:
            from skillforge.tracing.rerun_tracer import RerunTracer

            tracer = RerunTracer()
            self.plugins.manager.register(tracer, name=f"rerun-tracer-{id(tracer)}")
        env = TracedEnv(self._first_env, run)
        summary: dict[str, Any] = {"status": "running", **{k: v for k, v in sel.items()}, "seed": self.resolved.seed}
        started = time.perf_counter()
        try:
            run.hooks.run_start(run)
            ctx = LearnerContext(run=run, config=self.resolved, env=env, make_env=self._env_for,
                                 env_factory=self.env_factory, seed=self.resolved.seed, plugins=self.plugins)
            summary.update(self.learner.run(ctx))
            summary["status"] = "completed"
        except Interrupted as exc:  # stopped on request, its checkpoint written: the summary says how to go on
            summary.update(exc.summary)
            summary["status"], summary["error"] = "interrupted", str(exc)
            raise
        except BaseException as exc:
            summary["status"] = "interrupted" if _caused_by_interrupt(exc) else "failed"
            summary["error"] = f"{type(exc).__name__}: {exc}"
            (run_dir / "error.txt").write_text(traceback.format_exc())
            raise
        finally:
            for key, value in _episode_stats(env.episodes).items():  # the learner's own numbers win
                summary.setdefault(key, value)
            summary["wall_time_s"] = round(time.perf_counter() - started, 3)
            summary["run_dir"] = str(run_dir)
            summary["trace"] = str(run.trace_path) if trace.enabled else None
            env.close()
            try:
                run.hooks.run_end(run, summary)
            finally:
                if tracer is not None:
                    self.plugins.manager.unregister(tracer)
                try:
                    write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
                except OSError as exc:  # the disk that failed the run may fail this too: keep the run's own error
                    print(f"summary.json not written: {exc.strerror or exc}", file=sys.stderr)
        return run_dir


    def _execute_follower(self) -> None:
        with tempfile.TemporaryDirectory(prefix=f"skillforge-rank{process_rank()}-") as scratch:
            run = RunContext(run_dir=Path(scratch), config=self.resolved.to_dict(),
                             trace=dataclasses.replace(self.resolved.trace, enabled=False))
            ctx = LearnerContext(run=run, config=self.resolved, env=self._first_env, make_env=self._env_for,
                                 env_factory=self.env_factory, seed=self.resolved.seed, plugins=self.plugins)
            try:
                self.learner.run(ctx)
            finally:
                self._first_env.close()


def _caused_by_interrupt(exc: BaseException | None) -> bool:
    """Ctrl-C or SIGTERM, also when a library turned the KeyboardInterrupt into an error of its own."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


def process_rank() -> int:
    """This process's rank under torchrun (0 when not distributed)."""
    return int(os.environ.get("RANK", "0"))


def _episode_stats(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    if not episodes:
        return {"episodes": 0}
    n = len(episodes)
    return {
        "episodes": n,
        "success_rate": sum(bool(e["success"]) for e in episodes) / n,
        "mean_return": sum(e["return"] for e in episodes) / n,
        "mean_length": sum(e["length"] for e in episodes) / n,
    }
