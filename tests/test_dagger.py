"""The dagger learner: expert labels from the workers, the aggregated set, the fit, runs, resume, torchrun."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from torchrun_helpers import run_two_ranks, torchrun

from skillforge.cli import main
from skillforge.config import compose
from skillforge.env_factory import EnvFactory
from skillforge.errors import ConfigError
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.dagger.imitation import Dagger, DemonstrationSet, random_shift
from skillforge.plugins.learners.policies.config import ActorConfig
from skillforge.plugins.learners.policies.networks import actor_model
from skillforge.plugins.learners.policies.observations import ObservationLayout
from skillforge.plugins.learners.policies.policy import build_actor
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
from skillforge.plugins.learners.policies.workers import EXPERT_KEY, ExpertLabels, make_vector_env

REACH = ["task=reach", "learner=dagger", "learner.num_envs=2", "learner.rollout_steps=16", "learner.batch_size=8",
         "learner.eval_episodes=0", "learner.progress=false", "task.max_steps=6", "seed=3"]


def reach_actor(layout):
    return build_actor(actor_model(ActorConfig(), layout, 4), layout, "cpu")


def reach_envs(labels: bool = True):
    registry = load_plugins().registry
    cfg = compose(registry, REACH)
    vector = make_vector_env(EnvFactory(cfg.to_dict()), [0, 1], subprocess=False, expert_labels=labels)
    layout = ObservationLayout.from_space(vector.single_observation_space)
    return cfg, layout, TrainingEnvs(vector, layout, seeds=[3, 4], max_episode_length=6)


def test_the_expert_label_belongs_to_the_observation_it_comes_with():
    import gymnasium

    env = ExpertLabels(gymnasium.make("skillforge/Reach-v0"))
    _, info = env.reset(seed=1)
    np.testing.assert_allclose(info[EXPERT_KEY], env.unwrapped.expert_action())
    _, _, _, _, info = env.step(info[EXPERT_KEY])
    np.testing.assert_allclose(info[EXPERT_KEY], env.unwrapped.expert_action())
    env.label(False)
    assert EXPERT_KEY not in env.step(np.zeros(4, np.float32))[4]
    env.close()


def test_training_envs_carry_labels_and_can_stop_the_labelling():
    _, _, envs = reach_envs()
    assert envs.expert_actions.shape == (2, 4)
    envs.step(torch.zeros(2, 4))
    assert envs.expert_actions.shape == (2, 4)
    envs.label_with_expert(False)
    envs.step(torch.zeros(2, 4))
    assert envs.expert_actions is None
    envs.close()


def test_the_demonstration_set_keeps_uint8_images_and_replaces_the_oldest_when_full():
    import gymnasium

    space = gymnasium.spaces.Dict({"image": gymnasium.spaces.Box(0, 255, (4, 4, 3), np.uint8),
                                   "proprio": gymnasium.spaces.Box(-1, 1, (2,), np.float32)})
    layout = ObservationLayout.from_space(space)
    data = DemonstrationSet(layout, num_actions=1, capacity=5)
    for k in range(3):  # 6 samples into 5 rows: the first is gone
        obs = {"image": np.full((2, 4, 4, 3), 10 * k, np.uint8), "proprio": np.full((2, 2), k, np.float32)}
        data.add(obs, np.array([[2 * k], [2 * k + 1]], np.float32))
    assert len(data) == 5 and data.columns["image"].dtype == np.uint8
    assert sorted(data.labels[:, 0].tolist()) == [1, 2, 3, 4, 5]
    batch, labels, weights = data.sample(64, np.random.default_rng(0), "cpu")
    assert torch.all(weights == 1.0)  # every sample weighs the same unless last_weight says otherwise
    assert batch["image"].shape == (5, 3, 4, 4)  # never more rows than stored
    # each sampled image matches its label's row: image value 10k belongs to labels 2k and 2k+1
    np.testing.assert_allclose(batch["image"][:, 0, 0, 0].numpy() * 255, 10 * (labels[:, 0].numpy() // 2), atol=1e-3)


def test_a_random_shift_moves_each_image_by_at_most_its_pixels_and_keeps_the_rest():
    images = np.zeros((200, 12, 12, 3), np.uint8)
    images[:, 6, 5] = 255  # one bright pixel at row 6, column 5
    shifted = random_shift(images, 2, np.random.default_rng(0))
    assert shifted.shape == images.shape and shifted.dtype == np.uint8
    rows, cols = np.nonzero(shifted[..., 0])[1:]
    assert len(rows) == 200  # the pixel is never pushed out or duplicated
    assert set(rows - 6) == set(cols - 5) == {-2, -1, 0, 1, 2}  # every offset up to 2 px, none beyond
    assert random_shift(images, 0, np.random.default_rng(0)) is images


def test_the_demonstration_set_shifts_images_only_when_asked():
    import gymnasium

    space = gymnasium.spaces.Dict({"image": gymnasium.spaces.Box(0, 255, (8, 8, 3), np.uint8),
                                   "proprio": gymnasium.spaces.Box(-1, 1, (2,), np.float32)})
    layout = ObservationLayout.from_space(space)
    image = np.zeros((1, 8, 8, 3), np.uint8)
    image[0, 4, 4] = 255
    plain, shifted = DemonstrationSet(layout, 1, 1), DemonstrationSet(layout, 1, 1, image_shift=3)
    for data in (plain, shifted):
        data.add({"image": image, "proprio": np.ones((1, 2), np.float32)}, np.zeros((1, 1), np.float32))
    rng = np.random.default_rng(1)
    assert all(plain.sample(1, rng, "cpu")[0]["image"][0, 0, 4, 4] == 1.0 for _ in range(20))
    assert any(shifted.sample(1, rng, "cpu")[0]["image"][0, 0, 4, 4] == 0.0 for _ in range(20))
    with pytest.raises(ConfigError, match="learner.shift=-1"):
        DemonstrationSet(layout, 1, 1, image_shift=-1)


def test_a_samples_images_shift_together_so_the_first_and_current_frame_stay_aligned():
    import gymnasium

    box = gymnasium.spaces.Box(0, 255, (8, 8, 3), np.uint8)
    layout = ObservationLayout.from_space(gymnasium.spaces.Dict({"image": box, "first_image": box}))
    data = DemonstrationSet(layout, 1, 64, image_shift=3)
    image = np.zeros((64, 8, 8, 3), np.uint8)
    image[:, 4, 4] = 255
    data.add({"image": image, "first_image": image.copy()}, np.zeros((64, 1), np.float32))
    batch, _, _ = data.sample(64, np.random.default_rng(2), "cpu")
    assert not torch.equal(batch["image"], torch.from_numpy(image).permute(0, 3, 1, 2) / 255.0)  # it did shift
    assert torch.equal(batch["image"], batch["first_image"])  # by the same offset in both groups
    only = DemonstrationSet(layout, 1, 64, image_shift=3, shift_groups=["image"])
    only.add({"image": image, "first_image": image.copy()}, np.zeros((64, 1), np.float32))
    batch, _, _ = only.sample(64, np.random.default_rng(2), "cpu")
    assert not torch.equal(batch["image"], torch.from_numpy(image).permute(0, 3, 1, 2) / 255.0)
    assert torch.equal(batch["first_image"], torch.from_numpy(image).permute(0, 3, 1, 2) / 255.0)  # left alone
    with pytest.raises(ConfigError, match="learner.shift_groups names wrist_image; the image groups are first_image, image"):
        DemonstrationSet(layout, 1, 1, image_shift=3, shift_groups=["wrist_image"])


def test_beta_falls_linearly_from_its_start_to_zero_at_the_last_iteration():
    cfg, layout, envs = reach_envs()

    dagger = Dagger(reach_actor(layout), envs, layout, iterations=5, steps_per_env=2, updates=1,
                             batch_size=4, learning_rate=1e-3, beta=0.8, seed=0, device="cpu")
    assert [round(dagger.beta(i), 3) for i in range(5)] == [0.8, 0.6, 0.4, 0.2, 0.0]
    with pytest.raises(ConfigError, match="learner.beta"):
        Dagger(reach_actor(layout), envs, layout, iterations=5, steps_per_env=2, updates=1,
                        batch_size=4, learning_rate=1e-3, beta=1.5, seed=0, device="cpu")
    envs.close()


def test_the_imitation_rate_falls_by_a_cosine_to_its_final_value_and_stays_fixed_without_one():
    cfg, layout, envs = reach_envs()

    kwargs = {"iterations": 5, "steps_per_env": 2, "updates": 1, "batch_size": 4, "beta": 0.5, "seed": 0,
              "device": "cpu"}
    decayed = Dagger(reach_actor(layout), envs, layout, learning_rate=1e-3, final_learning_rate=1e-4,
                              **kwargs)
    rates = [decayed.learning_rate(i) for i in range(5)]
    assert rates[0] == pytest.approx(1e-3) and rates[-1] == pytest.approx(1e-4)
    assert rates[2] == pytest.approx(5.5e-4) and all(a > b for a, b in itertools.pairwise(rates))
    decayed.collect(0)
    decayed.fit(3)  # the optimizer steps with the iteration's rate
    assert decayed.optimizer.param_groups[0]["lr"] == pytest.approx(rates[3])
    fixed = Dagger(reach_actor(layout), envs, layout, learning_rate=1e-3, **kwargs)
    assert [fixed.learning_rate(i) for i in range(5)] == pytest.approx([1e-3] * 5)
    with pytest.raises(ConfigError, match="learner.learning_rate_final=0.0 must be a learning rate > 0"):
        Dagger(reach_actor(layout), envs, layout, learning_rate=1e-3, final_learning_rate=0.0, **kwargs)
    envs.close()


def test_each_episodes_last_action_weighs_what_last_weight_says():
    """The action that ends an episode (where a grasp closes) can weigh more in the loss than the others."""
    cfg, layout, envs = reach_envs()

    dagger = Dagger(reach_actor(layout), envs, layout, iterations=1, steps_per_env=13, updates=2,
                             batch_size=8, learning_rate=1e-3, beta=1.0, seed=0, device="cpu", last_weight=3.0)
    dagger.collect(0)
    episodes = int(envs.stats.drain()[0])
    weights = dagger.data.weights[:len(dagger.data)]
    assert episodes >= 4 and int(np.sum(weights == 3.0)) == episodes  # 2 envs, 13 steps, at most 6 an episode
    assert np.all((weights == 1.0) | (weights == 3.0))
    assert np.isfinite(dagger.fit(0))
    with pytest.raises(ConfigError, match="learner.last_weight=0.0 must be a weight > 0"):
        Dagger(reach_actor(layout), envs, layout, iterations=1, steps_per_env=2, updates=1,
                        batch_size=4, learning_rate=1e-3, beta=1.0, seed=0, device="cpu", last_weight=0.0)
    envs.close()


def test_last_steps_weighs_the_moves_before_the_last_one_too():
    """With last_steps=2 the move before each episode's last action weighs as much (the clamp needs both)."""
    weighted = {}
    for steps in (1, 2):  # the same seeds and the expert's actions only: the same episodes both times
        cfg, layout, envs = reach_envs()
        dagger = Dagger(reach_actor(layout), envs, layout, iterations=2, steps_per_env=7, updates=1,
                                 batch_size=8, learning_rate=1e-3, beta=1.0, seed=0, device="cpu", last_weight=3.0,
                                 last_steps=steps)
        dagger.collect(0)
        dagger.collect(0)  # the expert again; an episode cut by the rollout's end keeps its rows across the two
        weighted[steps] = set(np.flatnonzero(dagger.data.weights[:len(dagger.data)] == 3.0).tolist())
        if steps == 1:
            envs.close()
    num_envs = envs.num_envs
    assert weighted[1] and weighted[1] < weighted[2]
    assert weighted[2] == weighted[1] | {row - num_envs for row in weighted[1] if row >= num_envs}
    with pytest.raises(ConfigError, match="learner.last_steps=0 must be at least 1"):
        Dagger(reach_actor(layout), envs, layout, iterations=1, steps_per_env=2, updates=1,
                        batch_size=4, learning_rate=1e-3, beta=1.0, seed=0, device="cpu", last_steps=0)
    envs.close()


def test_imitation_fits_the_expert_on_the_states_it_visited():
    """Reach's expert is a clipped straight line to the target: a few hundred minibatches cut the error."""
    cfg, layout, envs = reach_envs()
    torch.manual_seed(0)

    dagger = Dagger(reach_actor(layout), envs, layout, iterations=4, steps_per_env=30, updates=0,
                             batch_size=32, learning_rate=3e-3, beta=1.0, seed=0, device="cpu")
    for k in range(4):
        dagger.collect(k)
    assert len(dagger.data) == 240
    dagger.updates = 1
    before = np.mean([dagger.fit(0) for _ in range(10)])
    dagger.updates = 300
    dagger.fit(0)
    dagger.updates = 1
    after = np.mean([dagger.fit(0) for _ in range(10)])
    assert after < 0.3 * before, (before, after)
    envs.close()


def test_a_dagger_run_imitates_with_a_falling_expert_share_and_writes_a_policy_ppo_can_start_from(tmp_path, capsys):
    assert main(["run", *REACH, "learner.max_iterations=2", "learner.updates=3", "learner.save_every=2",
                 "learner.learning_rate_final=1e-4", "trace=false", f"run.root={tmp_path}"]) == 0
    run_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    assert run_dir.parent.name == "reach-dagger"
    rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    rows = [r for r in rows if "iteration" in r]
    assert [(r["iteration"], r["phase"]) for r in rows] == [(1, "dagger"), (2, "dagger")]
    assert rows[0]["losses"]["imitation"] > 0 and rows[1]["demonstrations"] == 32
    assert rows[0]["expert_share"] == 0.5 and rows[1]["expert_share"] == 0.0
    assert [r["learning_rate"] for r in rows[:2]] == pytest.approx([1e-3, 1e-4])  # the imitation's schedule
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint

    payload = read_checkpoint(run_dir / "checkpoints" / "model_2.pt", "cpu")
    assert payload["skillforge"]["learner"] == "dagger" and set(payload) >= {"actor_state_dict", "optimizer_state_dict"}
    assert payload["skillforge"]["history"]["phase"] == ["dagger", "dagger"]
    assert (run_dir / "learning_curve.png").is_file()
    ppo = ["task=reach", "learner=ppo", "learner.num_envs=2", "learner.rollout_steps=16",
           "learner.algorithm.minibatch_size=8", "learner.eval_episodes=0", "learner.progress=false", "task.max_steps=6"]
    assert main(["run", *ppo, "learner.max_iterations=1", f"init={run_dir}", "learner.actor.init_std=0.2",
                 "trace=false", f"run.root={tmp_path}"]) == 0  # DAgger then PPO: two runs
    ppo_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    ppo_rows = [json.loads(line) for line in (ppo_dir / "metrics.jsonl").read_text().splitlines()]
    assert ppo_rows[0]["phase"] == "ppo" and abs(ppo_rows[0]["action_std"] - 0.2) < 0.05


def test_init_starts_dagger_from_a_trained_policy_and_refuses_one_that_does_not_fit(tmp_path, capsys):
    """learner.init: a second DAgger run goes on from the first one's actor (a rate of 1e-12 moves nothing, so the
    weights it saves are the ones it loaded); another network is refused before a run directory exists."""
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint

    args = [*REACH, "learner.max_iterations=1", "learner.updates=2", "trace=false"]
    assert main(["run", *args, f"run.root={tmp_path}"]) == 0
    source = Path(capsys.readouterr().out.strip().splitlines()[-1])
    assert main(["run", *args, f"init={source}", "learner.learning_rate=1e-12", f"run.root={tmp_path}"]) == 0
    out, err = capsys.readouterr()
    assert f"actor from learner.init={source}" in err
    start = read_checkpoint(source / "checkpoints" / "latest.pt")["actor_state_dict"]
    trained = read_checkpoint(Path(out.strip().splitlines()[-1]) / "checkpoints" / "latest.pt")["actor_state_dict"]
    weights = [k for k in start if "std" not in k and "normalizer" not in k]
    assert weights and all(torch.allclose(start[k], trained[k], atol=1e-6) for k in weights)
    code = main(["run", *args, f"init={source}", "learner.actor.hidden_dims=[64]", f"run.root={tmp_path / 'none'}"])
    err = capsys.readouterr().err
    assert code == 2 and "has another actor network (hidden_dims)" in err and err.count("\n") == 1
    code = main(["run", *args, f"init={source}", "learner.init_member=3", f"run.root={tmp_path / 'none'}"])
    err = capsys.readouterr().err
    assert code == 2 and "is one actor, not an ensemble; drop learner.init_member=3" in err
    assert not (tmp_path / "none").exists()


def test_a_resumed_dagger_run_goes_on_exactly_as_the_uninterrupted_one(tmp_path, capsys):
    """4 iterations straight against a run stopped by its budget after 1 and resumed for 3 more (the expert's
    share and the rate follow max_iterations, so both runs declare 4): the same metrics and weights, because the
    aggregated demonstrations, the sampling RNG, the optimizer and each worker's episode are kept."""
    from conftest import metric_rows

    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint

    args = [*REACH, "learner.updates=2", "learner.save_every=2", "learner.max_iterations=4", "trace=false"]
    runs = []
    for root, extra in (("a", []), ("b", ["learner.max_wall_time_s=1e-6"])):
        assert main(["run", *args, *extra, f"run.root={tmp_path / root}"]) == 0
        runs.append(Path(capsys.readouterr().out.strip().splitlines()[-1]))
    straight, first = runs
    assert (first / "checkpoints" / "demonstrations.npz").is_file()
    assert len(metric_rows(first)) == 1
    assert main(["run", *args, f"resume={first}", f"run.root={tmp_path / 'b'}"]) == 0
    resumed = Path(capsys.readouterr().out.strip().splitlines()[-1])
    keys = ("steps", "episodes", "success_rate", "mean_reward", "losses", "demonstrations")
    assert [{k: r[k] for k in keys} for r in metric_rows(straight)[1:]] == \
        [{k: r[k] for k in keys} for r in metric_rows(resumed)]
    a = read_checkpoint(straight / "checkpoints" / "latest.pt")["actor_state_dict"]
    b = read_checkpoint(resumed / "checkpoints" / "latest.pt")["actor_state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_resuming_dagger_from_an_older_checkpoint_says_its_demonstrations_start_empty(tmp_path, capsys):
    args = [*REACH, "learner.updates=2", "learner.eval_episodes=0", "trace=false", f"run.root={tmp_path}"]
    assert main(["run", *args, "learner.max_iterations=2", "learner.save_every=1"]) == 0
    first = Path(capsys.readouterr().out.strip().splitlines()[-1])  # its demonstrations are iteration 2's
    assert main(["run", *args, "learner.max_iterations=2", f"resume={first / 'checkpoints' / 'model_1.pt'}"]) == 0
    err = capsys.readouterr().err
    assert "resuming DAgger at iteration 1 without its aggregated demonstrations" in err and "iterations 2-2" in err
    assert main(["run", *args, "learner.max_iterations=2", f"resume={first / 'checkpoints' / 'model_1.pt'}",
                 "learner.actor.hidden_dims=[32]"]) == 2
    assert "was trained with another actor network" in capsys.readouterr().err


def test_dagger_on_a_task_without_an_expert_names_the_task_and_fails_before_a_run_directory(tmp_path, capsys,
                                                                                          monkeypatch):
    from skillforge.tasks.reach.env import ReachEnv

    monkeypatch.delattr(ReachEnv, "expert_action")
    assert main(["run", *REACH, "learner.max_iterations=2", "trace=false", f"run.root={tmp_path}"]) == 2
    err = capsys.readouterr().err
    assert "expert_action()" in err and "task 'reach'" in err and not tmp_path.joinpath("reach-dagger").exists()


# ---- the keypoint encoder -----------------------------------------------------------------
def test_the_soft_argmax_finds_a_bright_spot_where_it_is():
    from skillforge.plugins.learners.policies.models import SpatialSoftmaxEncoder

    encoder = SpatialSoftmaxEncoder((9, 9), 3, output_channels=[1], kernel_size=[1], stride=[1])
    with torch.no_grad():
        encoder.features[0].weight.fill_(20.0)
        encoder.features[0].bias.zero_()
    image = torch.zeros(2, 3, 9, 9)
    image[0, :, 2, 6] = 1.0  # row 2, column 6
    image[1, :, 8, 0] = 1.0
    with torch.no_grad():
        out = encoder(image)
    assert encoder.output_dim == 3 and out.shape == (2, 3)
    np.testing.assert_allclose(out[0, :2].numpy(), [0.5, -0.5], atol=0.02)  # x from the column, y from the row
    np.testing.assert_allclose(out[1, :2].numpy(), [-1.0, 1.0], atol=0.02)


def test_keypoint_actors_train_export_and_load_like_the_flat_cnn(tmp_path, capsys):
    assert main(["run", "task=grasp", "learner=dagger", "task.objects.count=1", "learner.actor.image_encoder=keypoints",
                 "learner.actor.cnn_kernels=[8,3]", "learner.actor.cnn_strides=[4,1]", "learner.actor.cnn_channels=[8,8]",
                 "learner.rollout_steps=8", "learner.batch_size=4", "learner.max_iterations=2",
                 "learner.updates=2", "learner.eval_episodes=0",
                 "learner.progress=false", "learner.subprocess_envs=false", "task.objects.pool_size=2",
                 "trace=false", f"run.root={tmp_path}"]) == 0
    run_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    from skillforge.plugins.learners.policies.models import KeypointCNNModel
    from skillforge.plugins.learners.policies.policy import load_policy

    policy = load_policy(run_dir / "checkpoints" / "model_2.pt")
    assert isinstance(policy.actor, KeypointCNNModel)
    obs = {"image": np.zeros((48, 48, 3), np.uint8), "proprio": np.zeros(7, np.float32),
           "privileged": np.zeros(7, np.float32)}
    assert policy.act(obs).shape == (3,)
    from skillforge.plugins.learners.dagger.config import DaggerConfig
    from skillforge.plugins.learners.dagger.learner import DaggerLearner

    with pytest.raises(ConfigError, match="image_encoder='resnet' is not one of flatten, keypoints"):
        DaggerLearner(DaggerConfig(actor=ActorConfig(image_encoder="resnet")))


@pytest.mark.skipif(torchrun() is None, reason="torchrun is not installed")
def test_two_processes_imitate_in_sync_under_torchrun(tmp_path):
    """Rank 0's actor is broadcast at the start and gradients are averaged: ranks stay equal."""
    proc, digests = run_two_ranks(["run", *REACH, "learner.num_envs=1", "learner.max_iterations=2",
                                   "learner.updates=3", f"run.root={tmp_path}"], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert set(digests) == {"0", "1"} and digests["0"] == digests["1"]
