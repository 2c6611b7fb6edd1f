"""Every task as a gymnasium id (``gymnasium.make("skillforge/Grasp-v0")``), without loading a plugin early.

``import skillforge`` must stay cheap (no gymnasium, no plugins), yet the ids must exist as soon as
gymnasium does. So the ids are read from a declaration, the ``skillforge.gym`` entry-point group
(``"skillforge/Grasp-v0" = "skillforge.tasks.grasp.plugin:grasp"``: id = plugin module : task name),
which costs no import, and are registered the moment gymnasium is imported (or at once, if it already
is). The env itself is built on ``gymnasium.make``, which is when the plugins load. Tasks that declare
no id still get one whenever plugins are loaded in a process that uses gymnasium.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from skillforge.plugin_manager import Plugins

GYM_GROUP = "skillforge.gym"
_plugins: Plugins | None = None  # gymnasium's own copy: gymnasium.make cannot be handed one


def default_gym_id(task: str) -> str:
    return f"skillforge/{task.title().replace('_', '')}-v0"


def make_task_env(task: str, overrides: list[str] | None = None, **_: object) -> Any:
    """Build a task env with its default robot and reward; ``overrides`` as on the command line."""
    from skillforge.config import compose
    from skillforge.env_factory import build_env
    from skillforge.plugin_manager import load_plugins

    global _plugins
    if _plugins is None:
        _plugins = load_plugins()
    resolved = compose(_plugins.registry, [f"task={task}", *(overrides or [])], need_learner=False)
    return build_env(resolved)


def _register(gym_id: str, task: str) -> None:
    import gymnasium

    if gym_id not in gymnasium.registry:
        gymnasium.register(gym_id, entry_point=make_task_env, kwargs={"task": task}, max_episode_steps=None,
                           disable_env_checker=True)


def register_declared_ids() -> list[str]:
    """The ids of the ``skillforge.gym`` entry-point group, registered with gymnasium; no plugin is imported."""
    from importlib.metadata import entry_points

    ids = []
    for ep in entry_points(group=GYM_GROUP):
        _register(ep.name, ep.attr or ep.name)
        ids.append(ep.name)
    return ids


def register_task_ids(plugins: Plugins) -> list[str]:
    """An id for every task of ``plugins`` (its ``gym_id`` or the default), if gymnasium is in use."""
    if "gymnasium" not in sys.modules:
        return []
    ids = []
    for spec in plugins.registry.all("task"):
        gym_id = spec.defaults.get("gym_id") or default_gym_id(spec.name)
        _register(gym_id, spec.name)
        ids.append(gym_id)
    return ids


class _AfterGymnasiumImport(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A one-shot import hook: lets gymnasium import as usual, then registers the declared ids."""

    def __init__(self) -> None:
        self._loader: importlib.abc.Loader | None = None

    def find_spec(self, fullname, path, target=None):  # type: ignore[override]
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        self._loader, spec.loader = spec.loader, self
        return spec

    def create_module(self, spec):  # type: ignore[override]
        return self._loader.create_module(spec)  # type: ignore[union-attr]

    def exec_module(self, module) -> None:
        module.__loader__ = module.__spec__.loader = self._loader
        self._loader.exec_module(module)  # type: ignore[union-attr]
        register_declared_ids()


def install() -> None:
    """Have the declared ids registered with gymnasium now, or as soon as it is imported."""
    if "gymnasium" in sys.modules:
        register_declared_ids()
    elif not any(isinstance(finder, _AfterGymnasiumImport) for finder in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasiumImport())
