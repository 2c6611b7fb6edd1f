"""One registry per component kind, filled by plugins through the ``skillforge_register_*`` hooks."""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from skillforge.errors import PluginError, UnknownComponentError

KINDS = ("robot", "task", "learner", "reward", "skill")


@dataclass(frozen=True, kw_only=True)
class PluginInfo:
    """Where a plugin came from, and whether it loaded."""

    name: str
    module: str
    distribution: str | None = None  # "skillforge-robotics 0.1.0"
    error: str | None = None  # one line, set when import or registration failed
    clash: bool = False  # the error is a name another plugin claims too: commands refuse to run until resolved


@dataclass(frozen=True, kw_only=True)
class ComponentSpec:
    """A registered component: how to build it and where it came from."""

    kind: str
    name: str
    factory: Callable[..., Any]
    config_cls: type
    description: str
    plugin: PluginInfo
    defaults: dict[str, Any] = field(default_factory=dict)  # e.g. a task's default robot and reward

    @property
    def source(self) -> str:
        return self.plugin.distribution or self.plugin.module


class Registry:
    """Components by kind and name, plus every plugin seen, broken ones included."""

    def __init__(self) -> None:
        self._components: dict[str, dict[str, ComponentSpec]] = {kind: {} for kind in KINDS}
        self.plugins: list[PluginInfo] = []
        self.clashes: list[str] = []  # names claimed twice, one line each: every command but `plugins` refuses them

    def check_clashes(self) -> None:
        """A name that two plugins claim is the user's to resolve before anything runs."""
        if self.clashes:
            raise PluginError(self.clashes[0] + (f" (and {len(self.clashes) - 1} more: skillforge plugins lists them)"
                                                 if len(self.clashes) > 1 else ""))

    def add(self, spec: ComponentSpec) -> None:
        table = self._components[spec.kind]
        if spec.name in table:
            other = table[spec.name]
            raise PluginError(
                f"{spec.kind} '{spec.name}' is registered twice: by plugin '{other.plugin.name}' "
                f"({other.source}) and by plugin '{spec.plugin.name}' ({spec.source}); "
                "uninstall or block one of them (SKILLFORGE_BLOCK_PLUGINS=name)"
            )
        table[spec.name] = spec

    def names(self, kind: str) -> list[str]:
        return sorted(self._components[kind])

    def all(self, kind: str) -> list[ComponentSpec]:
        return [self._components[kind][name] for name in self.names(kind)]

    def broken(self) -> list[PluginInfo]:
        return [plugin for plugin in self.plugins if plugin.error]

    def registered_by(self, plugin_name: str) -> list[ComponentSpec]:
        return [spec for kind in KINDS for spec in self.all(kind) if spec.plugin.name == plugin_name]

    def drop_plugin(self, plugin_name: str) -> None:
        """Forget what a plugin registered (it failed half-way through)."""
        for spec in self.registered_by(plugin_name):
            del self._components[spec.kind][spec.name]

    def get(self, kind: str, name: str) -> ComponentSpec:
        """The component, or an error listing what exists and which plugins failed to load."""
        table = self._components[kind]
        if name in table:
            return table[name]
        for plugin in self.broken():
            if plugin.name == name:
                raise PluginError(f"{kind} '{name}' comes from plugin '{plugin.name}', which failed: {plugin.error}")
        known = ", ".join(self.names(kind)) or "none"
        close = difflib.get_close_matches(name, table, n=1)
        hint = f"did you mean '{close[0]}'? " if close else ""
        broken = "".join(f"; plugin '{p.name}' failed to load: {p.error}" for p in self.broken())
        shown = f"'{name}'" if str(name).isprintable() else repr(name)
        raise UnknownComponentError(f"unknown {kind} {shown}: {hint}available: {known}{broken}")


class Registrar:
    """What a ``skillforge_register_*`` hook receives: adds components of one kind for one plugin."""

    def __init__(self, registry: Registry, kind: str, plugin: PluginInfo) -> None:
        self._registry = registry
        self.kind = kind
        self.plugin = plugin

    def add(
        self,
        name: str,
        factory: Callable[..., Any],
        config_cls: type,
        description: str,
        **defaults: Any,
    ) -> None:
        """Register ``name``; ``defaults`` carries kind-specific choices (``robot=``, ``reward=`` for tasks)."""
        self._registry.add(
            ComponentSpec(
                kind=self.kind,
                name=name,
                factory=factory,
                config_cls=config_cls,
                description=description,
                plugin=self.plugin,
                defaults=defaults,
            )
        )
