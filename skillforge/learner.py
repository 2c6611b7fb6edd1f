"""The learner interface: the one door between a run and whatever trains or acts in it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium

from skillforge.config import ResolvedConfig
from skillforge.env_factory import EnvFactory
from skillforge.runs import RunContext

if TYPE_CHECKING:
    from skillforge.plugin_manager import Plugins


@dataclass(kw_only=True)
class LearnerContext:
    """What a learner gets: the run, its config, a traced env, a way to make more envs, and the plugins."""

    run: RunContext
    config: ResolvedConfig
    env: gymnasium.Env  # env 0, traced
    make_env: Callable[[int], gymnasium.Env]  # index -> a fresh, untraced env (index 0 is ``env``)
    env_factory: EnvFactory  # picklable: builds the same env in a worker process
    seed: int
    plugins: Plugins  # to load a policy (plugins.load_policy) or look up a component (plugins.registry)


class Learner(Protocol):
    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        """Train or act; returns numbers for ``summary.json`` (the core adds run-level fields)."""
        ...


@runtime_checkable
class PreparesBeforeRun(Protocol):
    """A learner that checks its input against the plugins and the task before the run directory exists.

    ``Run`` calls ``prepare`` once, after building the env and before writing anything, so a bad skill
    expression or a task without the capability a learner needs costs no run directory.
    """

    def prepare(self, plugins: Plugins, env: gymnasium.Env) -> None: ...
