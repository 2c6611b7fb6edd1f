"""sparse_lift pays only a held lift; shaped_lift's terms each push the way the docstring says."""

import pytest

import skillforge
from skillforge.config import compose
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.rewards.builtin import SparseSuccess as SparseLift
from skillforge.plugins.rewards.builtin import SparseSuccessConfig as SparseLiftConfig
from skillforge.plugins.rewards.lift import ShapedLift, ShapedLiftConfig

IDLE = {"success": False, "grasped": False, "lift_height": 0.0, "distance": 0.3}


def test_sparse_lift_is_one_on_success_and_zero_otherwise():
    reward = SparseLift(SparseLiftConfig())
    assert reward.requires == ("success",)
    assert reward({**IDLE, "success": True}) == 1.0
    assert reward(IDLE) == 0.0
    assert SparseLift(SparseLiftConfig(value=5.0))({"success": True}) == 5.0


def test_shaped_lift_adds_approach_grasp_lift_and_success_terms():
    config = ShapedLiftConfig()
    reward = ShapedLift(config)
    assert reward(IDLE) == pytest.approx(-config.approach_weight * 0.3)
    assert reward({**IDLE, "distance": 0.1}) > reward(IDLE)  # closer is better
    assert reward({**IDLE, "grasped": True}) == pytest.approx(reward(IDLE) + config.grasp_weight)
    half = reward({**IDLE, "lift_height": config.lift_target / 2})
    assert half == pytest.approx(reward(IDLE) + config.lift_weight / 2)
    assert reward({**IDLE, "lift_height": 3.0}) == pytest.approx(reward(IDLE) + config.lift_weight)  # saturates
    best = reward({"success": True, "grasped": True, "lift_height": 0.25, "distance": 0.0})
    assert best == pytest.approx(config.grasp_weight + config.lift_weight + config.success_bonus)


def test_lift_rewards_are_registered_and_fit_the_grasp_task_but_not_reach():
    registry = load_plugins().registry
    assert registry.get("reward", "sparse_lift").plugin.name == "rewards"
    assert registry.get("reward", "shaped_lift").plugin.name == "lift_rewards"
    assert registry.get("task", "grasp").defaults["reward"] == "sparse_lift"
    from skillforge.env_factory import build_env

    env = build_env(compose(registry, ["task=grasp", "learner=scripted", "reward=shaped_lift"]))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert reward == pytest.approx(-0.5 * info["quantities"]["distance"], abs=1e-3)  # nothing grasped on step one
    env.close()
    with pytest.raises(skillforge.ConfigError, match="grasped"):
        build_env(compose(registry, ["task=reach", "learner=scripted", "reward=shaped_lift"]))
