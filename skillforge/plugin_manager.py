"""Finding plugins: the ``skillforge`` entry-point group, built-ins included, each isolated.

As in pluggy's eggsample, the caller builds the plugins once (:func:`load_plugins`) and passes the
:class:`Plugins` on; nothing here is global. A plugin that raises on import or registration is
recorded with a one-line error instead of taking the tool down; ``SKILLFORGE_BLOCK_PLUGINS=a,b``
skips plugins by entry-point name.
"""

from __future__ import annotations

import contextlib
import importlib
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import pluggy

from skillforge import hookspecs
from skillforge.errors import PluginError
from skillforge.headless import prefer_egl_without_display
from skillforge.hooks import Hooks
from skillforge.registry import KINDS, PluginInfo, Registrar, Registry

ENTRY_POINT_GROUP = "skillforge"
BLOCK_ENV = "SKILLFORGE_BLOCK_PLUGINS"
AUTOLOAD_ENV = "SKILLFORGE_DISABLE_PLUGIN_AUTOLOAD"  # 1: skillforge's own plugins only (as pytest's switch)
BUILTIN_DISTRIBUTION = "skillforge-robotics"


@dataclass(frozen=True)
class Plugins:
    """The plugin manager and the registry built from it: made once by the caller, passed to what needs it."""

    manager: pluggy.PluginManager
    registry: Registry
    hooks: Hooks = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "hooks", Hooks(self.manager))

    def load_policy(self, source: str, device: str = "cpu") -> Any:
        """What a plugin's ``skillforge_load_policy`` makes of ``source``, or None when no plugin claims it."""
        return self.hooks.load_policy(source, device)

    @contextlib.contextmanager
    def registered(self, plugin: object, name: str) -> Iterator[None]:
        """``plugin`` (a tracer, say) receives hooks inside the block only."""
        self.manager.register(plugin, name=name)
        try:
            yield
        finally:
            self.manager.unregister(plugin)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _distribution(ep: EntryPoint) -> str | None:
    dist = getattr(ep, "dist", None)
    return f"{dist.name} {dist.version}" if dist is not None else None


def _builtin(ep: EntryPoint) -> bool:
    dist = getattr(ep, "dist", None)
    return dist is not None and dist.name.replace("_", "-") == BUILTIN_DISTRIBUTION


def _blocked() -> set[str]:
    return {name.strip() for name in os.environ.get(BLOCK_ENV, "").split(",") if name.strip()}


def new_plugin_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager(ENTRY_POINT_GROUP)
    pm.add_hookspecs(hookspecs)
    return pm


def load_entry_points(pm: pluggy.PluginManager) -> list[PluginInfo]:
    """Import every entry point of the group; failures become PluginInfo with ``error`` set.

    With ``SKILLFORGE_DISABLE_PLUGIN_AUTOLOAD=1`` only skillforge's own (built-in) entry points load. Two
    distributions declaring one entry-point name is a clash: neither replaces the other silently; the built-in (or
    else the first by distribution name) loads, the other is recorded as broken with both named, and every command
    but ``skillforge plugins`` refuses to run until the user resolves it."""
    infos: list[PluginInfo] = []
    seen: dict[str, str] = {}
    builtins_only = os.environ.get(AUTOLOAD_ENV, "").strip() not in ("", "0")
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: (e.name, not _builtin(e), _distribution(e) or "")):
        if ep.name in _blocked() or (builtins_only and not _builtin(ep)):
            continue
        if ep.name in seen:
            clash = (f"plugin name '{ep.name}' is declared by {seen[ep.name]} and by {_distribution(ep) or ep.value}; "
                     f"uninstall one of them or block it (SKILLFORGE_BLOCK_PLUGINS={ep.name} blocks both)")
            infos.append(PluginInfo(name=f"{ep.name}@{_distribution(ep) or ep.value}", module=ep.value,
                                    distribution=_distribution(ep), error=clash, clash=True))
            continue
        seen[ep.name] = _distribution(ep) or ep.value
        info = PluginInfo(name=ep.name, module=ep.value, distribution=_distribution(ep))
        try:
            pm.register(ep.load(), name=ep.name)
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not take the others down
            info = PluginInfo(name=ep.name, module=ep.value, distribution=info.distribution, error=_one_line(exc))
        infos.append(info)
    return infos


def register_module(pm: pluggy.PluginManager, module_name: str, name: str | None = None) -> PluginInfo:
    """Register a plugin module by import path (for tests and scripts that are not installed)."""
    module = importlib.import_module(module_name)
    pm.register(module, name=name or module_name)
    return PluginInfo(name=name or module_name, module=module_name)


def _register_hooks(pm: pluggy.PluginManager) -> dict[str, pluggy.HookCaller]:
    hook = pm.hook
    return {"robot": hook.skillforge_register_robots, "task": hook.skillforge_register_tasks,
            "learner": hook.skillforge_register_learners, "reward": hook.skillforge_register_rewards,
            "skill": hook.skillforge_register_skills}


def build_registry(pm: pluggy.PluginManager, plugins: list[PluginInfo]) -> Registry:
    """Call each plugin's register hooks separately, so one failing plugin is attributed and skipped."""
    registry = Registry()
    by_name = {info.name: info for info in plugins}
    callers = _register_hooks(pm)
    for kind in KINDS:
        for impl in reversed(callers[kind].get_hookimpls()):  # registration order
            info = by_name.get(impl.plugin_name)
            if info is None or info.error:
                continue
            try:
                impl.function(registrar=Registrar(registry, kind, info))
            except PluginError as exc:  # a name clash: the later plugin is set aside, and every command but
                by_name[info.name] = PluginInfo(name=info.name, module=info.module, distribution=info.distribution,
                                                error=str(exc), clash=True)  # refuses to run until resolved
            except Exception as exc:  # noqa: BLE001 - reported as the plugin's error
                by_name[info.name] = PluginInfo(
                    name=info.name, module=info.module, distribution=info.distribution,
                    error=f"registering {kind}s: {_one_line(exc)}",
                )
    registry.plugins = [by_name[info.name] for info in plugins]
    registry.clashes = [info.error for info in registry.plugins if info.clash and info.error]
    for info in registry.broken():  # drop what a half-registered plugin left behind
        registry.drop_plugin(info.name)
    return registry


def load_plugins(modules: Iterable[str] = (), *, entry_points_too: bool = True) -> Plugins:
    """The installed plugins (the entry-point group) plus ``modules`` (import paths, for uninstalled ones).

    Their tasks also become gymnasium ids when gymnasium is in use (``skillforge.gym_ids``).
    """
    prefer_egl_without_display()  # before any plugin imports MuJoCo
    pm = new_plugin_manager()
    infos = load_entry_points(pm) if entry_points_too else []
    infos += [register_module(pm, module) for module in modules]
    plugins = Plugins(pm, build_registry(pm, infos))
    from skillforge.gym_ids import register_task_ids

    register_task_ids(plugins)
    return plugins
