"""The grasp task's scripted expert: which grasp it picks, and that its choices still lift."""

import numpy as np
import pytest
from skillforge.tasks.grasp.expert import GraspPose, nearest_good_grasp, scripted_grasp
from skillforge.tasks.grasp.objects.tools import TEST_TOOLS

from skillforge.config import compose
from skillforge.env_factory import build_env
from skillforge.evaluation import trial_options
from skillforge.plugin_manager import default_registry


def pose(x: float, yaw: float, score: float, blocked: int = 0) -> GraspPose:
    return GraspPose(np.array([x, 0.0]), yaw, 0.02, score, blocked)


def test_without_slack_the_best_holding_grasp_wins_and_with_slack_the_nearest_good_one():
    best, near_but_worse, near_but_bad = pose(0.10, 0.0, 1.0), pose(0.01, 0.0, 1.2), pose(0.0, 0.0, 3.0)
    candidates = [best, near_but_worse, near_but_bad]
    jaw = np.zeros(2)
    assert nearest_good_grasp(candidates, 0.0, jaw, 0.0) is best
    assert nearest_good_grasp(candidates, 0.5, jaw, 0.0) is near_but_worse  # within the slack, 9 cm nearer
    assert nearest_good_grasp(candidates, 0.5, np.array([0.1, 0.0]), 0.0) is best
    assert nearest_good_grasp([], 0.5, jaw, 0.0) is None


def test_slack_never_trades_an_unblocked_grasp_for_a_blocked_one_and_turning_counts_as_distance():
    free, blocked = pose(0.10, 0.0, 1.0), pose(0.0, 0.0, 0.5, blocked=3)
    assert nearest_good_grasp([free, blocked], 5.0, np.zeros(2), 0.0) is free
    straight, turned = pose(0.03, 0.0, 1.0), pose(0.0, np.pi / 2, 1.0)  # 3 cm away, or a quarter turn away
    assert nearest_good_grasp([straight, turned], 0.5, np.zeros(2), 0.0) is straight


@pytest.mark.parametrize("slack", [0.0, 0.2])
def test_the_expert_lifts_every_test_tool_with_and_without_slack(slack):
    _, registry = default_registry()
    env = build_env(compose(registry, ["task=grasp", "learner=scripted", "task.objects=tools", "task.num_objects=1",
                                       "task.image_obs=false", f"task.expert_grasp_slack={slack}"]))
    try:
        lifted = []
        for seed, tool in enumerate(TEST_TOOLS):
            env.reset(seed=5000 + seed, options=trial_options(tool, 0))
            lifted.append(bool(scripted_grasp(env.unwrapped).get("success")))
        assert all(lifted), dict(zip(TEST_TOOLS, lifted))
    finally:
        env.close()
