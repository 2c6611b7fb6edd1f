"""Plugins that clash or that a user wants kept out: a name claimed twice is refused naming both, `skillforge
plugins` still shows it, and SKILLFORGE_DISABLE_PLUGIN_AUTOLOAD=1 loads skillforge's own plugins only."""

from dataclasses import dataclass
from types import SimpleNamespace

import pluggy
import pytest

from skillforge import PluginError
from skillforge import plugin_manager as pm_module
from skillforge.cli import main
from skillforge.plugin_manager import build_registry, load_plugins, new_plugin_manager
from skillforge.registry import PluginInfo


@dataclass(kw_only=True)
class NoConfig:
    pass


class Stacker:
    def __init__(self, task: str) -> None:
        self.task = task

    @pluggy.HookimplMarker("skillforge")
    def skillforge_register_tasks(self, registrar):
        registrar.add(self.task, object, NoConfig, "stacks")


def test_a_name_registered_twice_sets_the_second_plugin_aside_and_is_refused_naming_both():
    pm = new_plugin_manager()
    pm.register(Stacker("stack"), name="alpha")
    pm.register(Stacker("stack"), name="beta")
    infos = [PluginInfo(name="alpha", module="a", distribution="alpha-dist 1.0"),
             PluginInfo(name="beta", module="b", distribution="beta-dist 2.0")]
    registry = build_registry(pm, infos)
    kept = registry.get("task", "stack").plugin.name  # the registry is still whole: one of them has the name
    (clash,) = registry.clashes
    assert "alpha-dist 1.0" in clash and "beta-dist 2.0" in clash
    assert [p.name for p in registry.broken()] == [{"alpha": "beta", "beta": "alpha"}[kept]]
    with pytest.raises(PluginError, match="registered twice"):
        registry.check_clashes()


def _entry_point(name: str, dist: str, plugin: object):
    return SimpleNamespace(name=name, value=f"{dist}.plugin", group="skillforge",
                           dist=SimpleNamespace(name=dist, version="1.0"), load=lambda: plugin)


def test_a_third_party_entry_point_never_replaces_a_builtin_of_its_name(monkeypatch, capsys):
    real = list(pm_module.entry_points(group="skillforge"))
    builtin = next(ep for ep in real if ep.name == "ppo")
    fake = _entry_point("ppo", "evil-ppo", Stacker("evil"))
    monkeypatch.setattr(pm_module, "entry_points", lambda group: [fake, *real])
    registry = load_plugins().registry
    assert registry.get("learner", "ppo").plugin.module == builtin.value  # the built-in kept
    assert any("'ppo' is declared by skillforge-robotics" in c and "evil-ppo" in c for c in registry.clashes)
    assert main(["plugins"]) == 0 and "BROKEN" in capsys.readouterr().out  # shown, not crashed
    assert main(["show", "task=reach", "learner=scripted"]) == 2
    assert "evil-ppo" in capsys.readouterr().err


def test_the_autoload_switch_loads_skillforges_own_plugins_only(monkeypatch):
    real = list(pm_module.entry_points(group="skillforge"))
    monkeypatch.setattr(pm_module, "entry_points", lambda group: [*real, _entry_point("extra", "someone", Stacker("x"))])
    assert "x" in load_plugins().registry.names("task")
    monkeypatch.setenv("SKILLFORGE_DISABLE_PLUGIN_AUTOLOAD", "1")
    registry = load_plugins().registry
    assert "x" not in registry.names("task") and "reach" in registry.names("task")


class Crashing:
    @pluggy.HookimplMarker("skillforge")
    def skillforge_episode_start(self, run, event):
        raise ZeroDivisionError("the plugin's own bug")


def test_a_plugin_that_raises_in_a_hook_is_named_with_the_hook_in_one_line():
    from skillforge.hooks import Hooks

    pm = new_plugin_manager()
    pm.register(Crashing(), name="crashy")
    with pytest.raises(PluginError, match=r"^plugin 'crashy' raised in hook skillforge_episode_start: "
                                          r"ZeroDivisionError: the plugin's own bug$") as caught:
        Hooks(pm).episode_start(run=None, event=None)
    assert isinstance(caught.value.__cause__, ZeroDivisionError)  # the original is chained, for the traceback
