from dataclasses import dataclass

import pluggy
import pytest

from skillforge import PluginError, UnknownComponentError
from skillforge.plugin_manager import build_registry, load_plugins, new_plugin_manager
from skillforge.registry import PluginInfo, Registrar, Registry


@dataclass(kw_only=True)
class NoConfig:
    pass


def _registrar(registry, kind, name):
    return Registrar(registry, kind, PluginInfo(name=name, module=f"tests.{name}", distribution=f"{name}-dist 1.0"))


def test_builtins_come_from_the_entry_point_group_with_their_distribution():
    registry = load_plugins().registry
    for kind, name in [("robot", "iiwa14"), ("task", "reach"), ("learner", "scripted"), ("reward", "sparse_success")]:
        spec = registry.get(kind, name)
        assert spec.plugin.distribution.startswith("skillforge-robotics ")
        assert spec.description


def test_two_plugins_registering_one_name_is_an_error_naming_both():
    registry = Registry()
    _registrar(registry, "task", "alpha").add("stack", object, NoConfig, "first")
    with pytest.raises(PluginError, match="alpha.*beta"):
        _registrar(registry, "task", "beta").add("stack", object, NoConfig, "second")


def test_unknown_name_lists_what_exists_and_suggests_the_closest():
    registry = Registry()
    _registrar(registry, "task", "alpha").add("reach", object, NoConfig, "reach")
    with pytest.raises(UnknownComponentError, match="did you mean 'reach'.*available: reach"):
        registry.get("task", "raech")


class RaisingPlugin:
    @pluggy.HookimplMarker("skillforge")
    def skillforge_register_tasks(self, registrar):
        registrar.add("half", object, NoConfig, "registered before the failure")
        raise RuntimeError("assets missing")


class GoodPlugin:
    @pluggy.HookimplMarker("skillforge")
    def skillforge_register_tasks(self, registrar):
        registrar.add("fine", object, NoConfig, "works")


def test_a_plugin_failing_in_registration_is_recorded_and_the_others_load():
    pm = new_plugin_manager()
    pm.register(RaisingPlugin(), name="raising")
    pm.register(GoodPlugin(), name="good")
    infos = [PluginInfo(name="raising", module="x"), PluginInfo(name="good", module="y")]
    registry = build_registry(pm, infos)
    assert registry.names("task") == ["fine"]  # the half-registered task is dropped
    (broken,) = registry.broken()
    assert broken.name == "raising" and "RuntimeError: assets missing" in broken.error
    with pytest.raises(UnknownComponentError, match="raising.*assets missing"):
        registry.get("task", "half")
