"""Finding plugins: the ``skillforge`` entry-point group, built-ins included, each isolated.

A plugin that raises on import or registration is recorded with a one-line error instead of
taking the tool down; ``SKILLFORGE_BLOCK_PLUGINS=a,b`` skips plugins by entry-point name.
"""

from __future__ import annotations

import importlib
import os
from functools import lru_cache
from importlib.metadata import EntryPoint, entry_points

import pluggy

from skillforge import hookspecs
from skillforge.errors import PluginError
from skillforge.registry import KINDS, PluginInfo, Registrar, Registry

ENTRY_POINT_GROUP = "skillforge"
BLOCK_ENV = "SKILLFORGE_BLOCK_PLUGINS"


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _distribution(ep: EntryPoint) -> str | None:
    dist = getattr(ep, "dist", None)
    return f"{dist.name} {dist.version}" if dist is not None else None


def _blocked() -> set[str]:
    return {name.strip() for name in os.environ.get(BLOCK_ENV, "").split(",") if name.strip()}


def new_plugin_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager(ENTRY_POINT_GROUP)
    pm.add_hookspecs(hookspecs)
    return pm


def load_plugins(pm: pluggy.PluginManager) -> list[PluginInfo]:
    """Import every entry point of the group; failures become PluginInfo with ``error`` set."""
    infos: list[PluginInfo] = []
    seen: set[str] = set()
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        if ep.name in seen or ep.name in _blocked():
            continue
        seen.add(ep.name)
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


def build_registry(pm: pluggy.PluginManager, plugins: list[PluginInfo]) -> Registry:
    """Call each plugin's register hooks separately, so one failing plugin is attributed and skipped."""
    registry = Registry()
    by_name = {info.name: info for info in plugins}
    for kind in KINDS:
        caller = getattr(pm.hook, f"skillforge_register_{kind}s")
        for impl in reversed(caller.get_hookimpls()):  # registration order
            info = by_name.get(impl.plugin_name)
            if info is None or info.error:
                continue
            try:
                impl.function(registrar=Registrar(registry, kind, info))
            except PluginError:
                raise  # a name clash is the user's to resolve, not a plugin to skip
            except Exception as exc:  # noqa: BLE001 - reported as the plugin's error
                by_name[info.name] = PluginInfo(
                    name=info.name, module=info.module, distribution=info.distribution,
                    error=f"registering {kind}s: {_one_line(exc)}",
                )
    registry.plugins = [by_name[info.name] for info in plugins]
    for info in registry.broken():  # drop what a half-registered plugin left behind
        registry.drop_plugin(info.name)
    return registry


@lru_cache(maxsize=1)
def default_registry() -> tuple[pluggy.PluginManager, Registry]:
    """The process-wide plugin manager and registry, loaded once from the installed entry points."""
    from skillforge.gym_envs import register_gym_envs

    pm = new_plugin_manager()
    registry = build_registry(pm, load_plugins(pm))
    register_gym_envs(registry)
    return pm, registry
