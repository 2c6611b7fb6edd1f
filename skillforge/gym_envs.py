"""Every registered task is also a gymnasium env id (``gymnasium.make("skillforge/Reach-v0")``)."""

from __future__ import annotations

import gymnasium

from skillforge.env_factory import build_env
from skillforge.registry import Registry


def make_task_env(task: str, overrides: list[str] | None = None, **_: object) -> gymnasium.Env:
    """Build a task env with its default robot and reward; ``overrides`` as on the command line."""
    from skillforge.config import compose
    from skillforge.plugin_manager import default_registry

    _, registry = default_registry()
    resolved = compose(registry, [f"task={task}", "learner=" + (registry.names("learner") or ["none"])[0],
                                  *(overrides or [])])
    return build_env(resolved)


def register_gym_envs(registry: Registry) -> list[str]:
    """Register each task under its ``gym_id`` (default ``skillforge/<Name>-v0``); returns the ids."""
    ids = []
    for spec in registry.all("task"):
        env_id = spec.defaults.get("gym_id") or f"skillforge/{spec.name.title().replace('_', '')}-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=make_task_env, kwargs={"task": spec.name},
                               max_episode_steps=None, disable_env_checker=True)
        ids.append(env_id)
    return ids
