"""One test per hook: each is called when and with what its docstring promises."""

from dataclasses import dataclass

import numpy as np
import pytest

from skillforge import hookimpl
from skillforge.config import compose
from skillforge.plugin_manager import build_registry, load_plugins, new_plugin_manager
from skillforge.registry import PluginInfo
from skillforge.runner import Run


@dataclass(kw_only=True)
class _Config:
    pass


def _registry_with(kind_plural: str):
    class Plugin:
        pass

    def register(registrar):
        registrar.add(f"my_{kind_plural}", object, _Config, f"a test {kind_plural[:-1]}")

    setattr(Plugin, f"skillforge_register_{kind_plural}", staticmethod(hookimpl(register)))
    pm = new_plugin_manager()
    pm.register(Plugin(), name="mine")
    return build_registry(pm, [PluginInfo(name="mine", module="tests.test_hooks")])


def _check_register(kind):
    registry = _registry_with(kind)
    spec = registry.get(kind[:-1], f"my_{kind}")
    assert spec.plugin.name == "mine" and spec.config_cls is _Config


def test_hook_register_robots():
    _check_register("robots")


def test_hook_register_tasks():
    _check_register("tasks")


def test_hook_register_learners():
    _check_register("learners")


def test_hook_register_rewards():
    _check_register("rewards")


def test_hook_register_skills():
    _check_register("skills")


class Recorder:
    """Records every tracing hook call of a real run."""

    def __init__(self):
        self.calls = []

    @hookimpl
    def skillforge_run_start(self, run):
        self.calls.append(("run_start", run.run_dir))

    @hookimpl
    def skillforge_run_end(self, run, summary):
        self.calls.append(("run_end", summary["status"]))

    @hookimpl
    def skillforge_episode_start(self, run, event):
        self.calls.append(("episode_start", event.episode, len(event.traced_bodies)))

    @hookimpl
    def skillforge_step(self, run, record):
        self.calls.append(("step", record.episode, record.step, record.global_step, record.action.shape))

    @hookimpl
    def skillforge_episode_end(self, run, event):
        self.calls.append(("episode_end", event.episode, event.length, event.success))

    @hookimpl
    def skillforge_skill_start(self, run, event):
        self.calls.append(("skill_start", event.skill, event.path))

    @hookimpl
    def skillforge_skill_end(self, run, event):
        self.calls.append(("skill_end", event.skill, event.outcome))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    plugins = load_plugins()
    pm, registry = plugins.manager, plugins.registry
    recorder = Recorder()
    pm.register(recorder, name="recorder")
    try:
        cfg = compose(registry, ["task=reach", "learner=scripted", "episodes=2", "trace=false",
                                 f"run.root={tmp_path_factory.mktemp('runs')}", "learner.progress=false"])
        Run(cfg, plugins).execute()
    finally:
        pm.unregister(recorder)
    return recorder.calls


def _named(calls, name):
    return [c for c in calls if c[0] == name]


def test_hook_run_start(recorded):
    assert recorded[0][0] == "run_start" and recorded[0][1].is_dir()


def test_hook_run_end(recorded):
    assert recorded[-1] == ("run_end", "completed")


def test_hook_episode_start(recorded):
    starts = _named(recorded, "episode_start")
    assert [s[1] for s in starts] == [0, 1] and all(s[2] > 5 for s in starts)


def test_hook_step(recorded):
    steps = _named(recorded, "step")
    assert [s[3] for s in steps] == list(range(len(steps)))  # global steps count up without gaps
    assert steps[0][2] == 0 and all(s[4] == (4,) for s in steps)


def test_hook_episode_end(recorded):
    ends = _named(recorded, "episode_end")
    assert [e[1] for e in ends] == [0, 1] and all(e[3] for e in ends)
    assert sum(e[2] for e in ends) == len(_named(recorded, "step"))


def test_hook_skill_start(recorded):
    assert _named(recorded, "skill_start") == [("skill_start", "reach_target", "ep0/reach_target"),
                                              ("skill_start", "reach_target", "ep1/reach_target")]


def test_hook_skill_end(recorded):
    assert [c[2] for c in _named(recorded, "skill_end")] == ["success", "success"]


class ConstantPolicyPlugin:
    @hookimpl
    def skillforge_load_policy(self, source, device):
        if not source.startswith("constant:"):
            return None
        value = float(source.split(":", 1)[1])

        class Policy:
            config = None

            def act(self, obs):
                return np.full((len(obs["state"]), 4), value, dtype=np.float32)

        return Policy()


def test_hook_load_policy(tmp_path):
    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.evaluation import EvalConfig, evaluate

    plugins = load_plugins()
    assert plugins.load_policy("constant:0") is None  # no plugin claims it yet
    plugins.manager.register(ConstantPolicyPlugin(), name="constant-policy")
    policy = plugins.load_policy("constant:0")
    resolved = compose(plugins.registry, ["task=reach"], need_learner=False)
    result, _ = evaluate("constant:0", EnvFactory(resolved.to_dict(), plugins=plugins),
                         EvalConfig(trials=2, workers=0, baseline=False, root=str(tmp_path)), plugins=plugins,
                         policy=policy, progress=False)
    assert result["source"] == "constant:0" and result["per_case"]["all"]["trials"] == 2
    assert result["success_rate"] == 0.0  # standing still never reaches a target
    plugins.manager.unregister(name="constant-policy")
    assert plugins.load_policy("constant:1") is None  # unregistered again
