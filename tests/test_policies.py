"""What ppo and dagger share: observation groups, training envs, policy files, the loader hook, export and ensembles."""

import shutil

import gymnasium
import numpy as np
import pytest
import torch
import yaml
from conftest import TINY_PPO, reach_obs, run_cli

import skillforge
from skillforge.config import compose
from skillforge.env_factory import EnvFactory
from skillforge.errors import CheckpointError, ConfigError
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.policies import loader
from skillforge.plugins.learners.policies.checkpoint import read_checkpoint, resolve_checkpoint, write_checkpoint
from skillforge.plugins.learners.policies.export import export_ensemble
from skillforge.plugins.learners.policies.export import main as export_main
from skillforge.plugins.learners.policies.observations import ObservationLayout, describe_spaces
from skillforge.plugins.learners.policies.policy import EnsembleActor, load_policy
from skillforge.plugins.learners.policies.vec_env import SUCCESS_KEY, TrainingEnvs
from skillforge.plugins.learners.policies.workers import make_vector_env
from skillforge.plugins.learners.ppo.learner import build_train_cfg
from skillforge.plugins.learners.ppo.runner import SkillforgeRunner


# ---- observations and training envs ---------------------------------------------------------
def test_dict_spaces_become_image_and_vector_groups_and_the_critic_sees_privileged():
    space = gymnasium.spaces.Dict({
        "image": gymnasium.spaces.Box(0, 255, (48, 48, 6), np.uint8),
        "proprio": gymnasium.spaces.Box(-1, 1, (9,), np.float32),
        "privileged": gymnasium.spaces.Box(-np.inf, np.inf, (7,), np.float32),
    })
    layout = ObservationLayout.from_space(space)
    assert layout.model_groups(True) == {"actor": ["image", "proprio"], "critic": ["image", "proprio", "privileged"]}
    assert layout.model_groups(False)["critic"] == ["image", "proprio"]
    assert layout.model_groups(True, ["proprio", "privileged"]) == {
        "actor": ["proprio", "privileged"], "critic": ["proprio", "privileged"]}
    with pytest.raises(ConfigError, match="learner.actor.observations names depth"):
        layout.model_groups(True, ["depth"])
    td = layout.to_tensordict({k: np.stack([s.sample() for _ in range(4)]) for k, s in space.spaces.items()})
    assert td["image"].shape == (4, 6, 48, 48) and td["image"].dtype == torch.float32
    assert 0.0 <= td["image"].min() and td["image"].max() <= 1.0 and td["privileged"].shape == (4, 7)


def test_training_envs_reset_in_the_step_they_end_and_flag_time_outs():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=reach", "learner=ppo", "task.max_steps=3"])
    vector = make_vector_env(EnvFactory(cfg.to_dict()), [0, 1], subprocess=False)
    layout = ObservationLayout.from_space(vector.single_observation_space)
    envs = TrainingEnvs(vector, layout, seeds=[3, 4], max_episode_length=3)
    first = envs.get_observations()["state"].clone()
    for _ in range(3):
        obs, rewards, dones, extras = envs.step(torch.zeros(2, 4))
    assert dones.tolist() == [1, 1] and extras["time_outs"].tolist() == [True, True]
    assert extras["log"][SUCCESS_KEY].tolist() == [0.0, 0.0]
    # the observation after the done is the next episode's first: arm at home again, a new target
    assert torch.allclose(obs["state"][:, :10], first[:, :10])
    assert not torch.allclose(obs["state"][:, 10:], first[:, 10:])
    assert envs.episode_length_buf.tolist() == [0, 0] and envs.stats.drain()[0] == 2
    envs.close()


# ---- policy files ---------------------------------------------------------------------------
def test_the_loaded_policy_acts_like_the_trained_actor(tmp_path):
    """Round trip: a live runner's deterministic actions equal those of its checkpoint, however it is named."""
    registry = load_plugins().registry
    cfg = compose(registry, TINY_PPO)
    vector = make_vector_env(EnvFactory(cfg.to_dict()), [0], subprocess=False)
    layout = ObservationLayout.from_space(vector.single_observation_space)
    envs = TrainingEnvs(vector, layout, seeds=[0], max_episode_length=6)
    train_cfg = build_train_cfg(cfg.learner, layout, 4)
    train_cfg["num_steps_per_env"] = 16
    runner = SkillforgeRunner(envs, dict(train_cfg), None, "cpu", on_iteration=lambda report: None)
    runner.learn(1)
    obs = reach_obs()
    with torch.inference_mode():
        expected = runner.alg.get_policy()(layout.to_tensordict(obs)).numpy()
    meta = {"learner": "ppo", "config": cfg.to_dict(), "model": {**train_cfg, "num_actions": 4},
            "spaces": describe_spaces(vector.single_observation_space, vector.single_action_space),
            "env_steps": 16, "history": {}}
    path = write_checkpoint(tmp_path / "checkpoints", runner.training_state(), 1, meta)
    envs.close()
    policy = load_policy(path)
    np.testing.assert_array_equal(policy.act(obs), expected)
    one_env = policy.act({k: v[0] for k, v in obs.items()})  # unbatched: one action (kernels differ by batch size)
    np.testing.assert_allclose(one_env, expected[0], rtol=1e-5, atol=1e-6)
    assert policy.config == cfg.to_dict() and policy.iteration == 1 and policy.card["learner"] == "ppo"
    pretrained = tmp_path / "pretrained"
    pretrained.mkdir()
    shutil.copy(path, pretrained / "reach_tiny.pt")
    assert loader.candidate_file("pretrained:reach_tiny", pretrained_dir=pretrained) == pretrained / "reach_tiny.pt"


def test_the_load_policy_hook_takes_run_dirs_files_and_pretrained_names_and_declines_others(ppo_run, tmp_path,
                                                                                            monkeypatch):
    plugins = load_plugins()
    obs = reach_obs(2)
    from_dir = plugins.load_policy(str(ppo_run))
    from_file = plugins.load_policy(str(ppo_run / "checkpoints" / "model_3.pt"))
    np.testing.assert_array_equal(from_dir.act(obs), from_file.act(obs))
    assert from_dir.act(obs).shape == (2, 4) and from_dir.config["select"]["learner"] == "ppo"
    monkeypatch.setattr(loader, "PRETRAINED_DIR", ppo_run / "checkpoints")
    np.testing.assert_array_equal(plugins.load_policy("pretrained:model_2").act(obs),
                                  load_policy(ppo_run / "checkpoints" / "model_2.pt").act(obs))
    scripted = tmp_path / "scripted_run"
    (scripted / "checkpoints").mkdir(parents=True)
    (scripted / "config.yaml").write_text(yaml.safe_dump({"select": {"learner": "scripted"}}))
    torch.save({"weights": torch.zeros(2)}, scripted / "checkpoints" / "latest.pt")  # another plugin's format
    for foreign in ("pretrained:no_such_policy", str(scripted), "scripted:expert"):
        assert loader.skillforge_load_policy(source=foreign, device="cpu") is None


@pytest.mark.parametrize("damage", ["truncated", "garbage", "foreign", "mismatched"])
def test_a_broken_checkpoint_is_a_one_line_checkpoint_error(ppo_run, tmp_path, damage):
    good = (ppo_run / "checkpoints" / "latest.pt").read_bytes()
    path = tmp_path / "model_9.pt"
    if damage == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif damage == "garbage":
        path.write_bytes(b"not a checkpoint at all" * 10)
    elif damage == "foreign":
        torch.save({"weights": torch.zeros(3)}, path)
    else:
        payload = read_checkpoint(ppo_run / "checkpoints" / "latest.pt")
        payload["actor_state_dict"] = {k: torch.zeros(2, 2) for k in payload["actor_state_dict"]}
        torch.save(payload, path)
    with pytest.raises(skillforge.CheckpointError) as err:
        load_policy(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message


def test_a_format_1_file_from_before_the_learner_split_still_loads_and_says_its_learner(ppo_run, tmp_path):
    """learner=ppo wrote format 1 (skillforge-ppo); a run that was all warm start was DAgger."""
    payload = read_checkpoint(ppo_run / "checkpoints" / "latest.pt")
    meta = payload["skillforge"]
    old_config = {**meta["config"], "learner": {"warm_start_iterations": 3, "max_iterations": 3}}
    payload["skillforge"] = {"format": "skillforge-ppo", "format_version": 1, "iteration": 3,
                             "config": old_config, "model": meta["model"], "spaces": meta["spaces"],
                             "env_steps": 48, "history": meta["history"]}
    torch.save(payload, tmp_path / "old.pt")
    policy = load_policy(tmp_path / "old.pt")
    assert policy.card["learner"] == "dagger" and "format 1" in policy.card["provenance"]["note"]
    np.testing.assert_array_equal(policy.act(reach_obs(2)), load_policy(ppo_run / "checkpoints" / "latest.pt").act(
        reach_obs(2)))


# ---- export and ensembles -------------------------------------------------------------------
def test_an_ensemble_export_acts_with_its_members_mean_clipped_action(ppo_run, tmp_path):
    members = [ppo_run / "checkpoints" / name for name in ("model_2.pt", "model_3.pt")]
    ensemble = tmp_path / "ensemble.pt"
    assert export_main([*map(str, members), str(ensemble)]) == 0
    obs = reach_obs()
    expected = np.mean([np.clip(load_policy(path).act(obs), -1, 1) for path in members], axis=0)
    policy = load_policy(ensemble)
    np.testing.assert_allclose(policy.act(obs), expected, rtol=1e-6, atol=1e-7)
    members_meta = torch.load(ensemble, weights_only=True)["skillforge"]["members"]
    assert [m["iteration"] for m in members_meta] == [2, 3] and policy.card["members"] == 2
    assert all(m["config"] == load_policy(members[0]).config for m in members_meta)
    assert policy.config == load_policy(members[0]).config

    other = torch.load(members[1], weights_only=True)
    other["skillforge"]["spaces"] = {**other["skillforge"]["spaces"], "changed": True}
    torch.save(other, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="has other spaces than"):
        export_ensemble([members[0], tmp_path / "other.pt"], tmp_path / "bad.pt")
    assert not (tmp_path / "bad.pt").exists()
    grown = export_ensemble([ensemble, members[0]], tmp_path / "grown.pt")  # an ensemble source adds its members
    assert [m["iteration"] for m in torch.load(grown, weights_only=True)["skillforge"]["members"]] == [2, 3, 2]
    expected = np.mean([np.clip(load_policy(path).act(obs), -1, 1) for path in [*members, members[0]]], axis=0)
    np.testing.assert_allclose(load_policy(grown).act(obs), expected, rtol=1e-6, atol=1e-7)
    assert export_main([str(grown), str(tmp_path / "second.pt"), "--members", "1"]) == 0  # one member alone
    second = load_policy(tmp_path / "second.pt")
    assert second.card["members"] == 1
    np.testing.assert_array_equal(second.act(obs), load_policy(members[1]).act(obs))
    assert export_main([str(grown), str(tmp_path / "none.pt"), "--members", "3"]) == 2  # grown holds 0 to 2
    assert not (tmp_path / "none.pt").exists()
    other = torch.load(members[1], weights_only=True)
    other["skillforge"]["model"]["actor"]["distribution_cfg"]["init_std"] = 0.15  # explores otherwise, acts alike
    torch.save(other, tmp_path / "narrower.pt")
    assert load_policy(export_ensemble([members[0], tmp_path / "narrower.pt"], tmp_path / "mixed.pt")).card[
        "members"] == 2
    other = torch.load(members[1], weights_only=True)
    other["skillforge"]["view"] = {"camera": {**other["skillforge"]["view"]["camera"], "fovy": 30.0}}
    torch.save(other, tmp_path / "other_view.pt")
    with pytest.raises(CheckpointError, match=r"trained with task.camera=.*fovy': 30.0"):
        export_ensemble([members[0], tmp_path / "other_view.pt"], tmp_path / "bad.pt")
    assert not (tmp_path / "bad.pt").exists()


def test_export_takes_shipped_policies_by_name_and_refuses_a_directory_target(ppo_run, tmp_path):
    assert resolve_checkpoint("pretrained:grasp") == loader.PRETRAINED_DIR / "grasp.pt"
    with pytest.raises(CheckpointError, match=r"no pretrained policy 'grap'; shipped: .*grasp"):
        resolve_checkpoint("pretrained:grap")
    assert export_main([str(ppo_run), str(tmp_path)]) == 2
    assert list(tmp_path.iterdir()) == []  # no temp file left behind
    latest = ppo_run / "checkpoints" / "latest.pt"
    before = latest.read_bytes()
    assert export_main([str(ppo_run), str(latest)]) == 2  # a policy-only file never replaces a resumable one
    assert latest.read_bytes() == before


def test_export_deploys_a_task_key_other_than_the_training_runs_and_says_so(ppo_run, tmp_path, capsys):
    """--task KEY=VALUE: the file's config (what eval builds the task from) takes the value, deployed_with keeps
    the training value, a table measured with the old value is dropped, and a camera or unknown key is refused."""
    evaluation = tmp_path / "eval.json"
    evaluation.write_text('{"source": "x", "success_rate": 0.5}')
    first = tmp_path / "first.pt"
    assert export_main([str(ppo_run), str(first), "--evaluation", str(evaluation)]) == 0
    deployed = tmp_path / "deployed.pt"
    assert export_main([str(first), str(deployed), "--task", "success_radius=0.05", "--task", "max_steps=9"]) == 0
    policy = load_policy(deployed)
    assert policy.config["task"]["success_radius"] == 0.05 and policy.config["task"]["max_steps"] == 9
    assert policy.card["deployed_with"] == {"task.success_radius": {"value": 0.05, "trained_with": 0.02},
                                            "task.max_steps": {"value": 9, "trained_with": 6}}
    assert policy.card["evaluation"] is None
    from skillforge.cli import _describe_policy

    shown = _describe_policy(str(deployed), load_plugins())
    assert "runs with (the training config, deployed_with applied)" in shown and "trained with:" not in shown
    again = tmp_path / "again.pt"  # a second deployment keeps what it was trained with
    assert export_main([str(deployed), str(again), "--task", "task.success_radius=0.03"]) == 0
    assert load_policy(again).card["deployed_with"]["task.success_radius"] == {"value": 0.03, "trained_with": 0.02}
    capsys.readouterr()
    assert export_main([str(first), str(tmp_path / "bad.pt"), "--task", "camera.fovy=40"]) == 2
    assert "a camera key changes what the policy sees" in capsys.readouterr().err
    assert export_main([str(first), str(tmp_path / "bad.pt"), "--task", "nope=1"]) == 2
    assert "--task nope: the policy's task config has no such key" in capsys.readouterr().err
    assert export_main([str(first), str(tmp_path / "bad.pt"), "--task", "max_steps"]) == 2
    assert "write KEY=VALUE" in capsys.readouterr().err
    assert not (tmp_path / "bad.pt").exists()


def test_a_medoid_ensemble_takes_one_members_action_the_one_nearest_the_others(ppo_run, tmp_path):
    """Two members aiming left and one right: the mean lands between them, the medoid on a left aim."""

    class Fixed(torch.nn.Module):
        def __init__(self, rows):
            super().__init__()
            self.rows = torch.tensor(rows, dtype=torch.float32)

        def forward(self, obs):
            return self.rows

    aims = [[[-0.8, 0.0], [0.3, 0.3]], [[-0.7, 0.1], [2.0, 0.3]], [[0.9, 0.0], [0.5, 0.3]]]  # 3 members, 2 envs
    medoid = EnsembleActor([Fixed(rows) for rows in aims], "medoid")(None)
    np.testing.assert_allclose(medoid.numpy(), [[-0.7, 0.1], [0.5, 0.3]], atol=1e-6)  # env 1: member 2 clipped to 1
    mean = EnsembleActor([Fixed(rows) for rows in aims])(None)
    np.testing.assert_allclose(mean.numpy(), [[-0.2, 1 / 30], [0.6, 0.3]], atol=1e-6)
    with pytest.raises(ConfigError, match="ensemble rule 'vote' is not one of mean, medoid"):
        EnsembleActor([Fixed(aims[0])], "vote")

    members = [ppo_run / "checkpoints" / name for name in ("model_2.pt", "model_3.pt")]
    ensemble = tmp_path / "medoid.pt"
    assert export_main([*map(str, members), str(ensemble), "--rule", "medoid"]) == 0
    policy = load_policy(ensemble)
    assert policy.actor.rule == "medoid"
    acted = policy.act(reach_obs())
    assert any(np.allclose(acted, np.clip(load_policy(path).act(reach_obs()), -1, 1), atol=1e-6) for path in members)
    with pytest.raises(CheckpointError, match="ensemble rule 'vote' is not one of"):
        export_ensemble(members, tmp_path / "bad.pt", "vote")
    payload = torch.load(ensemble, weights_only=True)
    payload["skillforge"]["ensemble_rule"] = "vote"
    torch.save(payload, tmp_path / "voting.pt")
    with pytest.raises(CheckpointError, match=r"voting.pt: ensemble rule 'vote' is not one of mean, medoid; export"):
        load_policy(tmp_path / "voting.pt")


def test_a_policy_only_export_acts_the_same_is_smaller_keeps_its_table_and_cannot_be_resumed(ppo_run, tmp_path):
    evaluation = tmp_path / "eval.json"
    evaluation.write_text('{"source": "x", "success_rate": 0.5, "per_case": {}, "eval_dir": "/somewhere"}')
    exported = tmp_path / "pretrained" / "reach.pt"
    assert export_main([str(ppo_run), str(exported), "--evaluation", str(evaluation)]) == 0
    latest = ppo_run / "checkpoints" / "latest.pt"
    assert exported.stat().st_size < latest.stat().st_size
    obs = reach_obs()
    np.testing.assert_array_equal(load_policy(exported).act(obs), load_policy(latest).act(obs))
    card = load_policy(exported).card
    assert card["evaluation"] == {"source": "x", "success_rate": 0.5, "per_case": {}}  # paths are not kept
    assert card["exported_from"] == str(latest) and card["learner"] == "ppo"
    with pytest.raises(CheckpointError, match="policy-only export"):
        read_checkpoint(exported)


def test_a_policy_reads_only_what_its_actor_was_trained_on(tmp_path, capsys):
    """The file's actor reads ``state``: it acts on an observation whose image has another size (another camera)
    as on its own, and an observation without ``state`` is refused naming it."""
    run_dir = run_cli(capsys, *TINY_PPO, "learner.max_iterations=1", "learner.actor.observations=[state]",
                      f"run.root={tmp_path}")
    policy = load_policy(resolve_checkpoint(run_dir))
    assert policy.layout.names == ["state"]
    obs = reach_obs(4)
    other_camera = {**obs, "image": np.zeros((4, 24, 24, 3), np.uint8)}
    np.testing.assert_array_equal(policy.act(other_camera), policy.act(obs))
    with pytest.raises(ConfigError, match="no 'state' entry"):
        policy.act({"image": obs["image"]})


def test_export_deploys_a_reward_key_and_keeps_the_table(ppo_run, tmp_path, capsys):
    """--reward KEY=VALUE: the file's reward section (what eval builds the task's reward from) takes the value, as
    a shipped translator's name for the path a training run read it from; it changes no action, so the table the
    file carries stays. An unknown reward key is refused naming it."""
    payload = read_checkpoint(resolve_checkpoint(ppo_run), for_training=False)
    payload["skillforge"]["config"]["reward"] = {"translator": "/gone/translator.pt", "image_weight": 0.005}
    trained = tmp_path / "trained.pt"
    torch.save(payload, trained)
    evaluation = tmp_path / "eval.json"
    evaluation.write_text('{"source": "x", "success_rate": 0.5}')
    shipped = tmp_path / "shipped.pt"
    assert export_main([str(trained), str(shipped), "--evaluation", str(evaluation),
                        "--reward", "translator=pretrained:tile-translator-open"]) == 0
    policy = load_policy(shipped)
    assert policy.config["reward"] == {"translator": "pretrained:tile-translator-open", "image_weight": 0.005}
    assert policy.card["deployed_with"] == {"reward.translator": {"value": "pretrained:tile-translator-open",
                                                                  "trained_with": "/gone/translator.pt"}}
    assert policy.card["evaluation"]["success_rate"] == 0.5
    capsys.readouterr()
    assert export_main([str(trained), str(tmp_path / "bad.pt"), "--reward", "nope=1"]) == 2
    assert "--reward nope: the policy's reward config has no such key" in capsys.readouterr().err


def test_export_refuses_a_view_key_only_for_an_actor_that_reads_images(tmp_path, capsys):
    """The shipped tile policy reads proprioception: the evaluations' views are a deployment key for it; the
    grasp policy reads its cameras, so its view's keys change what it sees."""
    views = tmp_path / "views.pt"
    assert export_main(["pretrained:tile-install", str(views), "--task", "views.image_size=64"]) == 0
    capsys.readouterr()
    assert export_main(["pretrained:grasp_tray", str(tmp_path / "bad.pt"), "--task", "cameras.distance=0.7"]) == 2
    assert "a camera key changes what the policy sees" in capsys.readouterr().err
