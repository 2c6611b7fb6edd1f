"""The ppo learner: rsl-rl's PPO on reach through the real CLI, checkpoints, resume, the policy loader, torchrun."""

import json
import shutil
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
import yaml
from skillforge.plugins.learners.ppo import plugin as ppo_plugin
from skillforge.plugins.learners.ppo.checkpoint import read_checkpoint, write_checkpoint
from skillforge.plugins.learners.ppo.config import PAPER, resolve_hyperparameters
from skillforge.plugins.learners.ppo.learner import PPOLearner, build_train_cfg
from skillforge.plugins.learners.ppo.observations import ObservationLayout, describe_spaces
from skillforge.plugins.learners.ppo.policy import load_policy
from skillforge.plugins.learners.ppo.runner import SkillforgeRunner
from skillforge.plugins.learners.ppo.vec_env import SUCCESS_KEY, TrainingEnvs
from skillforge.plugins.learners.ppo.workers import make_vector_env
from torchrun_helpers import run_two_ranks, torchrun

import skillforge
from skillforge.cli import main
from skillforge.config import compose
from skillforge.plugin_manager import load_plugins
from skillforge.tracing.reader import summarize

TINY = ["task=reach", "learner=ppo", "learner.num_envs=2", "learner.rollout_steps=16", "learner.minibatch_size=8",
        "learner.num_epochs=2", "learner.eval_episodes=1", "learner.progress=false", "task.max_steps=6", "seed=3"]


def run_cli(capsys, *args) -> Path:
    assert main(["run", *args]) == 0
    return Path(capsys.readouterr().out.strip().splitlines()[-1])


def metric_rows(run_dir: Path) -> list[dict]:
    rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    return [r for r in rows if "iteration" in r]


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    plugins = load_plugins()
    registry = plugins.registry
    from skillforge.runner import Run

    cfg = compose(registry, [*TINY, "learner.max_iterations=3", "learner.save_every=2", f"run.root={root}"])
    return Run(cfg, plugins).execute()


def reach_obs(batch: int = 3) -> dict[str, np.ndarray]:
    env = gymnasium.make("skillforge/Reach-v0")
    frames = [env.reset(seed=s)[0] for s in range(batch)]
    env.close()
    return {k: np.stack([f[k] for f in frames]) for k in frames[0]}


# ---- config -------------------------------------------------------------------------------
def test_paper_preset_resolves_table_2():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=reach", "learner=ppo", "learner.preset=paper"])
    hp = resolve_hyperparameters(cfg.learner)
    assert (hp.gamma, hp.learning_rate, hp.clip_param, hp.lam) == (0.993, 4e-4, 0.07, 0.95)
    assert (hp.rollout_steps, hp.num_epochs, hp.minibatch_size) == (2800, 10, 128)
    assert (hp.schedule, hp.share_cnn) == ("fixed", True)
    layout = ObservationLayout.from_space(gymnasium.make("skillforge/Reach-v0").observation_space)
    train = build_train_cfg(hp, layout, num_envs=2, num_actions=4, asymmetric_critic=True)
    algorithm = train["algorithm"]
    assert train["num_steps_per_env"] * 2 == 2800  # trajectory length N = num_steps_per_env x num_envs
    assert (algorithm["gamma"], algorithm["lam"], algorithm["clip_param"], algorithm["learning_rate"]) == (
        0.993, 0.95, 0.07, 4e-4)
    assert algorithm["num_learning_epochs"] == 10 and round(2800 / algorithm["num_mini_batches"]) == 127  # ~128
    assert train["actor"]["class_name"].endswith("CNNModel") and algorithm["share_cnn_encoders"] is True


def test_a_command_line_value_wins_over_the_preset():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=reach", "learner=ppo", "learner.preset=paper", "learner.gamma=0.9"])
    hp = resolve_hyperparameters(cfg.learner)
    assert hp.gamma == 0.9 and hp.clip_param == PAPER.clip_param


def test_a_bad_preset_or_rollout_fails_before_any_run_directory(tmp_path):
    registry = load_plugins().registry
    for bad in (["learner.preset=nope"], ["learner.rollout_steps=15", "learner.num_envs=2"]):
        cfg = compose(registry, ["task=reach", "learner=ppo", *bad])
        with pytest.raises(skillforge.ConfigError):
            PPOLearner(cfg.learner)


def test_dict_spaces_become_image_and_vector_groups_and_the_critic_sees_privileged():
    space = gymnasium.spaces.Dict({
        "image": gymnasium.spaces.Box(0, 255, (48, 48, 6), np.uint8),
        "proprio": gymnasium.spaces.Box(-1, 1, (9,), np.float32),
        "privileged": gymnasium.spaces.Box(-np.inf, np.inf, (7,), np.float32),
    })
    layout = ObservationLayout.from_space(space)
    assert layout.model_groups(True) == {"actor": ["image", "proprio"], "critic": ["image", "proprio", "privileged"]}
    assert layout.model_groups(False)["critic"] == ["image", "proprio"]
    td = layout.to_tensordict({k: np.stack([s.sample() for _ in range(4)]) for k, s in space.spaces.items()})
    assert td["image"].shape == (4, 6, 48, 48) and td["image"].dtype == torch.float32
    assert 0.0 <= td["image"].min() and td["image"].max() <= 1.0 and td["privileged"].shape == (4, 7)


# ---- the vector env -----------------------------------------------------------------------
def test_training_envs_reset_in_the_step_they_end_and_flag_time_outs():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=reach", "learner=ppo", "task.max_steps=3"])
    from skillforge.env_factory import EnvFactory

    vector = make_vector_env(EnvFactory(cfg.to_dict()), [0, 1], subprocess=False)
    layout = ObservationLayout.from_space(vector.single_observation_space)
    envs = TrainingEnvs(vector, layout, seeds=[3, 4], max_episode_length=3)
    first = envs.get_observations()["state"].clone()
    for step in range(3):
        obs, rewards, dones, extras = envs.step(torch.zeros(2, 4))
    assert dones.tolist() == [1, 1] and extras["time_outs"].tolist() == [True, True]
    assert extras["log"][SUCCESS_KEY].tolist() == [0.0, 0.0]
    # the observation after the done is the next episode's first: arm at home again, a new target
    assert torch.allclose(obs["state"][:, :10], first[:, :10])
    assert not torch.allclose(obs["state"][:, 10:], first[:, 10:])
    assert envs.episode_length_buf.tolist() == [0, 0] and envs.stats.drain()[0] == 2
    envs.close()


# ---- a run through the CLI ----------------------------------------------------------------
def test_a_ppo_run_writes_metrics_checkpoints_curve_tensorboard_and_trace(ppo_run):
    rows = metric_rows(ppo_run)
    assert [r["iteration"] for r in rows] == [1, 2, 3] and [r["steps"] for r in rows] == [16, 32, 48]
    for key in ("steps_per_s", "mean_reward", "success_rate", "mean_episode_length", "losses", "wall_time"):
        assert key in rows[-1]
    assert set(rows[-1]["losses"]) >= {"value", "surrogate", "entropy"}
    assert "eval_success_rate" in rows[1] and "eval_success_rate" not in rows[0]
    names = sorted(p.name for p in (ppo_run / "checkpoints").iterdir())
    assert names == ["latest.pt", "model_2.pt", "model_3.pt"]
    assert (ppo_run / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert list((ppo_run / "tensorboard").glob("events.out.tfevents.*"))
    summary = json.loads((ppo_run / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["iterations"] == 3
    assert summary["stop_reason"] == "max_iterations" and summary["headline"] == "evaluation"
    trace = summarize(ppo_run / "trace.rrd")  # the evaluation episodes at iterations 2 and 3, played by env 0
    assert trace["episodes"] == 2 and trace["steps"] == 12


def test_a_checkpoint_holds_rsl_rl_state_and_our_metadata(ppo_run):
    payload = read_checkpoint(ppo_run / "checkpoints" / "latest.pt")
    assert {"actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter"} <= set(payload)
    meta = payload["skillforge"]
    assert meta["iteration"] == payload["iter"] == 3 and meta["env_steps"] == 48
    assert meta["config"] == yaml.safe_load((ppo_run / "config.yaml").read_text())
    assert meta["spaces"]["observation"]["image"] == {"type": "Box", "shape": [48, 48, 3], "dtype": "uint8",
                                                      "low": 0.0, "high": 255.0}
    assert meta["skillforge_version"] == skillforge.__version__ and len(meta["history"]["steps"]) == 3


def test_the_loaded_policy_acts_like_the_trained_actor(tmp_path):
    """Round trip: a live runner's deterministic actions equal those of its checkpoint, however it is named."""
    registry = load_plugins().registry
    cfg = compose(registry, TINY)
    from skillforge.env_factory import EnvFactory

    vector = make_vector_env(EnvFactory(cfg.to_dict()), [0], subprocess=False)
    layout = ObservationLayout.from_space(vector.single_observation_space)
    envs = TrainingEnvs(vector, layout, seeds=[0], max_episode_length=6)
    hp = resolve_hyperparameters(cfg.learner)
    train_cfg = build_train_cfg(hp, layout, 1, 4, True)
    runner = SkillforgeRunner(envs, dict(train_cfg), None, "cpu", on_iteration=lambda report: None)
    runner.learn(1)
    obs = reach_obs()
    with torch.inference_mode():
        expected = runner.alg.get_policy()(layout.to_tensordict(obs)).numpy()
    meta = {"config": cfg.to_dict(), "model": {**train_cfg, "num_actions": 4}, "hyperparameters": {},
            "spaces": describe_spaces(vector.single_observation_space, vector.single_action_space),
            "env_steps": 16, "history": {}}
    path = write_checkpoint(tmp_path / "checkpoints", runner.training_state(), 1, meta)
    envs.close()
    policy = load_policy(path)
    np.testing.assert_array_equal(policy.act(obs), expected)
    one_env = policy.act({k: v[0] for k, v in obs.items()})  # unbatched: one action (kernels differ by batch size)
    np.testing.assert_allclose(one_env, expected[0], rtol=1e-5, atol=1e-6)
    assert policy.config == cfg.to_dict() and policy.iteration == 1
    pretrained = tmp_path / "pretrained"
    pretrained.mkdir()
    shutil.copy(path, pretrained / "reach_tiny.pt")
    assert ppo_plugin.checkpoint_for("pretrained:reach_tiny", pretrained_dir=pretrained) == pretrained / "reach_tiny.pt"


def test_the_load_policy_hook_takes_run_dirs_files_and_pretrained_names_and_declines_others(ppo_run, tmp_path,
                                                                                            monkeypatch):
    plugins = load_plugins()
    pm = plugins.manager
    obs = reach_obs(2)
    from_dir = pm.hook.skillforge_load_policy(source=str(ppo_run), device="cpu")
    from_file = pm.hook.skillforge_load_policy(source=str(ppo_run / "checkpoints" / "model_3.pt"), device="cpu")
    np.testing.assert_array_equal(from_dir.act(obs), from_file.act(obs))
    assert from_dir.act(obs).shape == (2, 4) and from_dir.config["select"]["learner"] == "ppo"
    monkeypatch.setattr(ppo_plugin, "PRETRAINED_DIR", ppo_run / "checkpoints")
    np.testing.assert_array_equal(pm.hook.skillforge_load_policy(source="pretrained:model_2", device="cpu").act(obs),
                                  load_policy(ppo_run / "checkpoints" / "model_2.pt").act(obs))
    scripted = tmp_path / "scripted_run"
    scripted.mkdir()
    (scripted / "config.yaml").write_text(yaml.safe_dump({"select": {"learner": "scripted"}}))
    for foreign in ("pretrained:no_such_policy", str(scripted), "scripted:expert"):
        assert ppo_plugin.skillforge_load_policy(source=foreign, device="cpu") is None


# ---- resume and broken checkpoints --------------------------------------------------------
def test_resume_continues_at_the_saved_iteration_in_a_new_run_directory(ppo_run, capsys):
    again = run_cli(capsys, *TINY, "learner.max_iterations=4", f"resume={ppo_run}", f"run.root={ppo_run.parents[1]}")
    assert again != ppo_run
    rows = metric_rows(again)
    assert [r["iteration"] for r in rows] == [4] and rows[0]["steps"] == 64
    payload = read_checkpoint(again / "checkpoints" / "latest.pt")
    assert payload["skillforge"]["iteration"] == 4 and payload["skillforge"]["history"]["iteration"] == [1, 2, 3, 4]
    summary = json.loads((again / "summary.json").read_text())
    assert summary["resumed_from"] == str(ppo_run / "checkpoints" / "latest.pt") and summary["iterations"] == 4


def test_a_finished_checkpoint_asks_for_more_iterations(ppo_run, capsys):
    assert main(["run", *TINY, "learner.max_iterations=3", f"learner.resume={ppo_run}",
                 f"run.root={ppo_run.parents[1]}"]) == 2
    assert "learner.max_iterations above 3" in capsys.readouterr().err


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


def test_resuming_on_other_spaces_is_a_checkpoint_error(ppo_run, capsys):
    code = main(["run", *TINY, "learner.max_iterations=5", f"learner.resume={ppo_run}", "task.camera.width=32",
                 f"run.root={ppo_run.parents[1]}"])
    assert code == 2 and "trained on other spaces" in capsys.readouterr().err


# ---- budgets and interrupts ---------------------------------------------------------------
def test_a_wall_time_budget_stops_after_the_iteration_that_exceeds_it(tmp_path, capsys):
    run_dir = run_cli(capsys, *TINY, "learner.max_iterations=50", "learner.max_wall_time_s=0.001",
                      "learner.eval_episodes=0", "trace=false", f"run.root={tmp_path}")
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["stop_reason"] == "max_wall_time_s" and summary["iterations"] == 1
    assert (run_dir / "checkpoints" / "model_1.pt").is_file() and (run_dir / "learning_curve.png").is_file()


def test_an_interrupted_run_still_draws_its_learning_curve(tmp_path, capsys, monkeypatch):
    calls = {"n": 0}
    step = TrainingEnvs.step

    def interrupt_in_the_second_iteration(self, actions):
        calls["n"] += 1
        if calls["n"] > 10:
            raise KeyboardInterrupt
        return step(self, actions)

    monkeypatch.setattr(TrainingEnvs, "step", interrupt_in_the_second_iteration)
    assert main(["run", *TINY, "learner.max_iterations=5", "trace=false", f"run.root={tmp_path}"]) == 130
    run_dir = next((tmp_path / "reach-ppo").iterdir())
    assert (run_dir / "learning_curve.png").is_file()
    assert json.loads((run_dir / "summary.json").read_text())["status"] == "interrupted"


# ---- scale-out ------------------------------------------------------------------------------
@pytest.mark.skipif(torchrun() is None, reason="torchrun is not installed")
def test_two_processes_train_data_parallel_on_cpu_with_gloo_and_end_identical(tmp_path):
    proc, digests = run_two_ranks(["run", *TINY, "learner.num_envs=1", "learner.max_iterations=2",
                                   f"run.root={tmp_path}"], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert set(digests) == {"0", "1"} and digests["0"] == digests["1"]
    written = list((tmp_path / "reach-ppo").iterdir())
    assert len(written) == 1  # only rank 0 has a run directory
    assert (written[0] / "checkpoints" / "latest.pt").is_file()
    rows = metric_rows(written[0])
    assert [r["steps"] for r in rows] == [32, 64]  # both ranks' rollouts count


def test_actor_obs_chooses_what_the_actor_sees_and_unknown_groups_are_named():
    import gymnasium
    import numpy as np
    from skillforge.plugins.learners.ppo.observations import ObservationLayout

    from skillforge.errors import ConfigError

    space = gymnasium.spaces.Dict({
        "image": gymnasium.spaces.Box(0, 255, (8, 8, 3), np.uint8),
        "proprio": gymnasium.spaces.Box(-1, 1, (3,), np.float32),
        "privileged": gymnasium.spaces.Box(-1, 1, (4,), np.float32)})
    layout = ObservationLayout.from_space(space)
    assert layout.model_groups(True) == {"actor": ["image", "proprio"], "critic": ["image", "proprio", "privileged"]}
    assert layout.model_groups(True, ["proprio", "privileged"]) == {
        "actor": ["proprio", "privileged"], "critic": ["proprio", "privileged"]}
    with pytest.raises(ConfigError, match="learner.actor_obs names depth"):
        layout.model_groups(True, ["depth"])


def test_an_ensemble_export_acts_with_its_members_mean_clipped_action(ppo_run, tmp_path):
    import torch
    from skillforge.plugins.learners.ppo.checkpoint import export_ensemble
    from skillforge.plugins.learners.ppo.export import main as export_main
    from skillforge.plugins.learners.ppo.policy import load_policy

    from skillforge.errors import CheckpointError

    members = [ppo_run / "checkpoints" / name for name in ("model_2.pt", "model_3.pt")]
    ensemble = tmp_path / "ensemble.pt"
    assert export_main([*map(str, members), str(ensemble)]) == 0
    obs = reach_obs()
    expected = np.mean([np.clip(load_policy(path).act(obs), -1, 1) for path in members], axis=0)
    policy = load_policy(ensemble)
    np.testing.assert_allclose(policy.act(obs), expected, rtol=1e-6, atol=1e-7)
    members_meta = torch.load(ensemble, weights_only=True)["skillforge"]["members"]
    assert [m["iteration"] for m in members_meta] == [2, 3]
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
    other = torch.load(members[1], weights_only=True)
    config = other["skillforge"]["config"]
    other["skillforge"]["config"] = {**config, "task": {**config["task"], "camera_distance": 1.25}}
    torch.save(other, tmp_path / "other_view.pt")
    with pytest.raises(CheckpointError, match=r"trained with task.camera_distance=1.25 where .* has None"):
        export_ensemble([members[0], tmp_path / "other_view.pt"], tmp_path / "bad.pt")
    assert not (tmp_path / "bad.pt").exists()


def test_export_takes_shipped_policies_by_name():
    from skillforge.plugins.learners.ppo.checkpoint import resolve_checkpoint
    from skillforge.plugins.learners.ppo.plugin import PRETRAINED_DIR

    from skillforge.errors import CheckpointError

    assert resolve_checkpoint("pretrained:grasp") == PRETRAINED_DIR / "grasp.pt"
    with pytest.raises(CheckpointError, match=r"no pretrained policy 'grap'; shipped: .*grasp"):
        resolve_checkpoint("pretrained:grap")


def test_a_medoid_ensemble_takes_one_members_action_the_one_nearest_the_others(ppo_run, tmp_path):
    """Two members aiming left and one right: the mean lands between them, the medoid on a left aim."""
    import torch
    from skillforge.plugins.learners.ppo.checkpoint import export_ensemble
    from skillforge.plugins.learners.ppo.export import main as export_main
    from skillforge.plugins.learners.ppo.policy import EnsembleActor, load_policy

    from skillforge.errors import CheckpointError, ConfigError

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
    with pytest.raises(CheckpointError, match=r"voting.pt: ensemble rule 'vote' is not one of mean, medoid; export its members again"):
        load_policy(tmp_path / "voting.pt")


def test_a_policy_only_export_acts_the_same_is_smaller_and_cannot_be_resumed(ppo_run, tmp_path, capsys):
    from skillforge.plugins.learners.ppo.checkpoint import read_checkpoint
    from skillforge.plugins.learners.ppo.export import main as export_main
    from skillforge.plugins.learners.ppo.policy import load_policy

    from skillforge.errors import CheckpointError

    exported = tmp_path / "pretrained" / "reach.pt"
    assert export_main([str(ppo_run), str(exported)]) == 0
    latest = ppo_run / "checkpoints" / "latest.pt"
    assert exported.stat().st_size < latest.stat().st_size
    obs = reach_obs()
    np.testing.assert_array_equal(load_policy(exported).act(obs), load_policy(latest).act(obs))
    with pytest.raises(CheckpointError, match="lacks critic_state_dict"):
        read_checkpoint(exported)
