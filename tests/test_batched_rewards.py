"""A learned reward scored in the learner's process (``learner.batch_rewards``) pays what the env itself pays.

The same tile segment, seeds and actions are stepped twice through the training envs: once with the reward in the
envs, once with the envs paying 0 and the learner scoring their frames in one batch a step. Episodes end inside
the test (``task.max_steps=3``), so the ended episode's last frame and the next one's start are covered, and so
is a step that ends on a fault (a NaN action: the env scores nothing, the learner neither). With
``learner.late_rewards`` the learner scores each step while the workers simulate the next, and PPO gets the same
rewards a step late: into the step they belong to, the rollout's last one before its returns.
"""

import numpy as np
import pytest
import torch

from skillforge.config import compose
from skillforge.env_factory import EnvFactory, build_env
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.policies.observations import ObservationLayout
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
from skillforge.plugins.learners.policies.workers import make_vector_env
from skillforge.reward import ScoredInBatches

SEGMENT = ["task=tile", "task.start=under_cell", "task.release=at_end", "task.max_steps=3", "task.context_pool=2"]
TRANSLATOR = ["reward.translator=pretrained:tile-translator", "reward.from_stroke=thread"]
FORMS = {  # the example's reward, and eqs. (8)-(10) on the clock
    "nearest, difference": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.005", "reward.timing=nearest",
                            "reward.difference=true"],
    "tracked, difference": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.005", "reward.timing=tracked",
                            "reward.difference=true"],
    "lfd on the clock": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.1"],
    "image tracking": ["reward=image_tracking", *TRANSLATOR],
    "the recipe's (examples/tile_install.yaml)": [
        "reward=lfd", "reward.translator=pretrained:tile-translator-open", "reward.from_stroke=thread",
        "reward.image_weight=0.005", "reward.timing=nearest", "reward.difference=true", "reward.robot_pixels=masked",
        "reward.goal_weight=1.0", "task.views.robot_mask=true", "task.grid.open_beyond=true",
        "task.views.episode_view=first"],
}


@pytest.fixture(scope="module")
def plugins():
    return load_plugins()


def training_envs(plugins, overrides: list[str], here: bool, subprocess: bool = False,
                  late: bool = False) -> TrainingEnvs:
    """Two training envs of the segment, the reward scored ``here`` (in the learner) or in the envs."""
    config = compose(plugins.registry, [*SEGMENT, *overrides], need_learner=False)
    batch = build_env(config).unwrapped.reward_fn.batch_scorer(2) if here else None
    vector = make_vector_env(EnvFactory(config.to_dict()), [0, 1], subprocess=subprocess,
                             learner_scored_reward=here)
    return TrainingEnvs(vector, ObservationLayout.from_space(vector.single_observation_space), seeds=[11, 12],
                        max_episode_length=3, reward_batch=batch, late_rewards=late)


def steps(envs: TrainingEnvs, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rewards and done flags of ``actions`` (steps x envs x 7)."""
    out = [envs.step(torch.as_tensor(a))[1:3] for a in actions]
    return np.array([r.numpy() for r, _ in out]), np.array([d.numpy() for _, d in out])


def rollout(plugins, overrides: list[str], here: bool, actions: np.ndarray, subprocess: bool = False):
    envs = training_envs(plugins, overrides, here, subprocess)
    try:
        return steps(envs, actions)
    finally:
        envs.close()


def random_actions(steps: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (steps, 2, 7)).astype(np.float32)


@pytest.mark.parametrize("form", list(FORMS))
def test_the_learner_scored_reward_is_the_envs_own(plugins, form):
    actions = random_actions(7)
    in_envs, done = rollout(plugins, FORMS[form], here=False, actions=actions)
    here, done_here = rollout(plugins, FORMS[form], here=True, actions=actions)
    assert done.sum() >= 4 and np.array_equal(done, done_here)  # episodes ended and started again
    assert np.abs(in_envs).max() > 0
    np.testing.assert_allclose(here, in_envs, rtol=1e-5, atol=1e-6)


def test_in_worker_processes_too_and_a_fault_is_paid_nothing(plugins):
    actions = random_actions(5, seed=1)
    actions[1, 1] = np.nan  # env 1's second step faults: its episode ends, the next starts
    in_envs, done = rollout(plugins, FORMS["nearest, difference"], here=False, actions=actions, subprocess=True)
    here, _ = rollout(plugins, FORMS["nearest, difference"], here=True, actions=actions, subprocess=True)
    assert done[1, 1] and in_envs[1, 1] == 0.0 == here[1, 1]
    np.testing.assert_allclose(here, in_envs, rtol=1e-5, atol=1e-6)


def test_only_the_learned_rewards_offer_it(plugins):
    for reward in ("lfd", "feature_tracking", "image_tracking"):
        config = compose(plugins.registry, [*SEGMENT, f"reward={reward}", *TRANSLATOR], need_learner=False)
        assert isinstance(build_env(config).unwrapped.reward_fn, ScoredInBatches)
    oracle = compose(plugins.registry, [*SEGMENT, "reward=tile_oracle"], need_learner=False)
    assert not isinstance(build_env(oracle).unwrapped.reward_fn, ScoredInBatches)


def test_a_resumed_run_goes_on_scoring_from_where_each_episode_was(plugins):
    """After a restore (a resumed run) the learner starts each env's episode again from its frame now: the next
    steps pay what an uninterrupted run pays."""
    actions = random_actions(5, seed=2)
    form = FORMS["nearest, difference"]
    first = training_envs(plugins, form, here=True)
    steps(first, actions[:2])  # both episodes two steps in
    state = first.state()
    expected, _ = steps(first, actions[2:])
    first.close()
    resumed = training_envs(plugins, form, here=True)
    try:
        resumed.restore(state)
        got, _ = steps(resumed, actions[2:])
    finally:
        resumed.close()
    assert np.abs(expected).max() > 0
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6)


def test_late_rewards_are_the_envs_own_a_step_late_with_the_same_episode_returns(plugins):
    """Scored while the workers simulate the next step (worker processes, so the step is really in flight): each
    step's rewards arrive during the next step, the last one from ``settle()``, and the episodes' returns and
    successes are the lock-step ones."""
    actions = random_actions(7, seed=3)
    actions[2, 0] = np.nan  # a fault on the way
    form = FORMS["nearest, difference"]
    expected_envs = training_envs(plugins, form, here=False, subprocess=True)
    late_envs = training_envs(plugins, form, here=True, subprocess=True, late=True)
    try:
        expected, done = steps(expected_envs, actions)
        arrived: list[np.ndarray] = []
        late_envs.on_late_rewards = lambda rewards: arrived.append(rewards.numpy().copy())
        paid_now, late_done = steps(late_envs, actions)
        assert len(arrived) == len(actions) - 1  # step t's rewards came during step t + 1
        late_envs.settle()
        expected_stats, late_stats = expected_envs.stats.drain(), late_envs.stats.drain()
    finally:
        expected_envs.close()
        late_envs.close()
    assert np.array_equal(done, late_done) and done.sum() >= 4 and np.abs(expected).max() > 0
    assert np.all(paid_now == 0.0)  # the workers pay nothing; the learner pays late
    np.testing.assert_allclose(np.array(arrived), expected, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(late_stats, expected_stats, rtol=1e-5, atol=1e-6)


def test_ppo_trains_on_the_same_rewards_when_they_come_a_step_late(plugins, tmp_path):
    """Two PPO iterations (episodes ending inside a rollout and across its end) with the rewards scored in lock
    step and a step late: the same storage, so the same update, the same metrics."""
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint
    from skillforge.testing import run_cli

    tiny = ["config=examples/tile_install.yaml", "task.context_pool=2", "task.max_steps=3", "task.views.names=[bottom]",
            "learner.num_envs=2", "learner.rollout_steps=10", "learner.algorithm.minibatch_size=5",
            "learner.max_iterations=2", "learner.eval_episodes=0", "learner.batch_rewards=true",
            "learner.progress=false", f"run.root={tmp_path}"]
    lock, late = (read_checkpoint(run_cli(*tiny, f"learner.late_rewards={flag}") / "checkpoints" / "latest.pt")
                  for flag in ("false", "true"))
    lock_rows, late_rows = lock["skillforge"]["history"], late["skillforge"]["history"]
    assert len(lock_rows["mean_reward"]) == 2 and not np.isnan(lock_rows["mean_reward"]).any()
    np.testing.assert_allclose(late_rows["mean_reward"], lock_rows["mean_reward"], rtol=1e-5)
    for name, weights in lock["actor_state_dict"].items():
        torch.testing.assert_close(late["actor_state_dict"][name], weights, rtol=1e-4, atol=1e-6)


def test_late_rewards_without_the_learners_batch_are_refused(plugins):
    from skillforge.errors import ConfigError
    from skillforge.plugins.learners.ppo.learner import PPOLearner

    with pytest.raises(ConfigError, match="set learner.batch_rewards=true too"):
        PPOLearner(compose(plugins.registry, [*SEGMENT, "learner=ppo", "learner.late_rewards=true"]).learner)
    from skillforge.plugins.learners.dagger.config import check_config

    dagger = compose(plugins.registry, [*SEGMENT, "learner=dagger", "learner.batch_rewards=true",
                                        "learner.late_rewards=true"]).learner
    with pytest.raises(ConfigError, match="dagger learns from the expert's actions"):
        check_config(dagger)
