"""Helpers for testing a plugin with the real components: its env built as a run builds it, its contract
checked, the command line run in-process.

    from skillforge.testing import check_task, load_plugins_with, make_env, run_cli

    def test_my_task_keeps_the_contract():
        env = make_env("my_task", "task.max_steps=10", plugins=load_plugins_with("my_task.plugin"))
        report = check_task(env)
        assert report["expert_success_rate"] >= 0.9

``check_task`` fails with one readable assertion per broken promise (a space, the reset's determinism, a
quantity a reward may read, a declared capability that does not work), so a plugin's test suite starts
with one line and grows from there.
"""

from __future__ import annotations

import io
import math
import sys
from contextlib import redirect_stdout
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import gymnasium

    from skillforge.plugin_manager import Plugins


def load_plugins_with(*modules: str) -> Plugins:
    """The installed plugins plus plugin modules that are not installed (import paths); a module that is
    installed already (an entry point names it) is not registered twice."""
    from importlib.metadata import entry_points

    from skillforge.plugin_manager import ENTRY_POINT_GROUP, load_plugins

    installed = {ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}
    return load_plugins([module for module in modules if module not in installed])


def make_env(task: str, *overrides: str, plugins: Plugins | None = None) -> gymnasium.Env:
    """Task ``task`` with its default robot and reward and ``overrides`` as on the command line."""
    from skillforge.config import compose
    from skillforge.env_factory import build_env
    from skillforge.plugin_manager import load_plugins

    plugins = plugins or load_plugins()
    return build_env(compose(plugins.registry, [f"task={task}", *overrides], need_learner=False))


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return bool(np.array_equal(np.asarray(a), np.asarray(b)))


def check_task(env: gymnasium.Env, episodes: int = 2, seed: int = 0) -> dict[str, Any]:
    """Assert the task keeps the gymnasium contract and every capability it declares; returns what it saw.

    Checks: observations lie in the observation space; a reset with the same seed gives the same
    observation; a step returns a finite float reward, bool flags and ``info["success"]`` and
    ``info["quantities"]`` with every quantity the task ``provides``; episodes end within the task's
    step limit. For each capability (``skillforge.capabilities``): the expert's actions fit the action
    space and ``episodes`` expert episodes run (their success rate is returned, not judged); every
    evaluation case resets; every location is a finite world point; the view is a dict.
    """
    from skillforge.capabilities import EvaluationCases, ExpertTask, ImageView, SkillControl, capabilities_of
    from skillforge.env import RobotTaskEnv

    task = env.unwrapped
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs), "reset's observation is outside the observation space"
    again, _ = env.reset(seed=seed)
    assert _same(obs, again), f"two resets with seed={seed} gave different observations; draw randomness from " \
                              "the rng reset_task receives"
    limit = task.max_episode_steps if isinstance(task, RobotTaskEnv) else 1000
    provides = task.provides if isinstance(task, RobotTaskEnv) else ("success",)
    report: dict[str, Any] = {"capabilities": capabilities_of(task)}
    obs, _ = env.reset(seed=seed)
    for step in range(limit + 1):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs), f"step {step}'s observation is outside the observation space"
        assert isinstance(reward, float) and math.isfinite(reward), f"step {step}: reward {reward!r} is not a finite float"
        assert isinstance(terminated, bool) and isinstance(truncated, bool), "terminated and truncated must be bools"
        assert isinstance(info.get("success"), bool), "info['success'] must be a bool"
        missing = [q for q in provides if q not in info.get("quantities", {})]
        assert not missing, f"quantities lack {', '.join(missing)}, which the task says it provides"
        if terminated or truncated:
            report["random_episode_length"] = step + 1
            break
    else:
        raise AssertionError(f"a random episode did not end within {limit} steps (the task's max_steps)")
    if isinstance(task, ExpertTask):
        successes = []
        for episode in range(episodes):
            env.reset(seed=seed + episode)
            for _ in range(limit):
                action = np.asarray(task.expert_action(), dtype=np.float32)
                assert action.shape == env.action_space.shape, f"expert_action() has shape {action.shape}, the " \
                                                               f"action space {env.action_space.shape}"
                _, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            successes.append(bool(info["success"]))
        report["expert_success_rate"] = sum(successes) / len(successes)
    if isinstance(task, EvaluationCases):
        plan = task.evaluation_cases()
        assert plan.cases, "evaluation_cases() returned no case"
        for case in plan.cases:
            env.reset(seed=seed, options=dict(case.options))
        report["evaluation_cases"] = [case.name for case in plan.cases]
    if isinstance(task, SkillControl):
        env.reset(seed=seed)
        for name in task.locatable():
            point = np.asarray(task.locate(name), dtype=float)
            assert point.shape == (3,) and np.all(np.isfinite(point)), f"locate({name!r}) is not a finite (x, y, z)"
        report["locations"] = task.locatable()
    if isinstance(task, ImageView):
        assert isinstance(task.view_config(), dict), "view_config() must return a dict"
    return report


def run_cli(*args: str) -> Path:
    """``skillforge run ARGS`` in this process (add ``run.root=`` for a temporary folder); the run directory.

    A non-zero exit is an AssertionError carrying the one-line error the command printed.
    """
    from skillforge.cli import main

    out, err = io.StringIO(), io.StringIO()
    previous = sys.stderr
    try:
        sys.stderr = err
        with redirect_stdout(out):
            code = main(["run", *args])
    finally:
        sys.stderr = previous
    assert code == 0, f"skillforge run {' '.join(args)} exited {code}: {err.getvalue().strip()[-500:]}"
    return Path(out.getvalue().strip().splitlines()[-1])
