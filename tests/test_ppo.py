"""The ppo learner: rsl-rl's PPO on reach through the real CLI: config sections, presets, runs, resume, init, torchrun."""

import json

import pytest
import torch
import yaml
from conftest import TINY_PPO, metric_rows, run_cli
from torchrun_helpers import run_two_ranks, torchrun

import skillforge
from skillforge.cli import main
from skillforge.config import compose
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.policies.checkpoint import read_checkpoint
from skillforge.plugins.learners.policies.observations import ObservationLayout
from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
from skillforge.plugins.learners.ppo.anchor import attach_anchor as attach
from skillforge.plugins.learners.ppo.learner import PPOLearner, build_train_cfg
from skillforge.tracing.reader import summarize

TINY = TINY_PPO


# ---- config -------------------------------------------------------------------------------
def test_the_grasp_tasks_paper_preset_is_table_2():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=grasp", "preset=paper"])
    assert cfg.selection["learner"] == "ppo"  # the preset chooses the learner it was written for
    alg = cfg.learner.algorithm
    assert (alg.gamma, alg.learning_rate, alg.clip_param, alg.lam) == (0.993, 4e-4, 0.07, 0.95)
    assert (cfg.learner.rollout_steps, alg.num_epochs, alg.minibatch_size) == (2800, 10, 128)
    assert (alg.schedule, cfg.learner.critic.share_cnn) == ("fixed", True)
    from skillforge.env_factory import build_env

    env = build_env(cfg)
    train = build_train_cfg(cfg.learner, ObservationLayout.from_space(env.observation_space), 3)
    env.close()
    algorithm = train["algorithm"]
    assert train["num_steps_per_env"] * 2 == 2800  # trajectory length N = num_steps_per_env x num_envs
    assert algorithm["num_learning_epochs"] == 10 and round(2800 / algorithm["num_mini_batches"]) == 127  # ~128
    assert train["actor"]["class_name"].endswith("CNNModel") and algorithm["share_cnn_encoders"] is True


def test_a_command_line_value_wins_over_the_preset_and_a_preset_belongs_to_its_task():
    registry = load_plugins().registry
    cfg = compose(registry, ["task=grasp", "preset=paper", "learner.algorithm.gamma=0.9"])
    assert cfg.learner.algorithm.gamma == 0.9 and cfg.learner.algorithm.clip_param == 0.07
    with pytest.raises(skillforge.ConfigError, match="task 'reach' has no preset 'paper'; its presets: none"):
        compose(registry, ["task=reach", "learner=ppo", "preset=paper"])
    with pytest.raises(skillforge.ConfigError, match="preset=paper of task 'grasp' is for learner=ppo, not dagger"):
        compose(registry, ["task=grasp", "learner=dagger", "preset=paper"])


def test_a_bad_rollout_or_schedule_fails_before_any_run_directory():
    registry = load_plugins().registry
    for bad in (["learner.rollout_steps=15", "learner.num_envs=2"], ["learner.algorithm.schedule=cosine"],
                ["learner.actor.image_encoder=resnet"]):
        with pytest.raises(skillforge.ConfigError):  # the ranges when composed, the rollout's multiple when built
            PPOLearner(compose(registry, ["task=reach", "learner=ppo", *bad]).learner)


def test_an_old_flat_ppo_config_is_read_in_todays_sections_and_an_old_warm_start_is_sent_to_dagger():
    from skillforge.plugins.learners.ppo.config import upgrade

    new = upgrade({"preset": "paper", "gamma": None, "clip_param": 0.1, "image_encoder": "keypoints",
                   "asymmetric_critic": False, "max_iterations": 9, "actor_obs": None})
    assert new["algorithm"]["gamma"] == 0.993 and new["algorithm"]["clip_param"] == 0.1
    assert new["actor"] == {"image_encoder": "keypoints"} and new["critic"]["privileged"] is False
    assert new["critic"]["share_cnn"] is True and new["rollout_steps"] == 2800 and new["max_iterations"] == 9
    with pytest.raises(skillforge.ConfigError, match="from before learner=dagger: its first 40 iterations"):
        upgrade({"warm_start_iterations": 40, "max_iterations": 40})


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


def test_a_ppo_checkpoint_holds_rsl_rl_state_and_says_who_made_it(ppo_run):
    payload = read_checkpoint(ppo_run / "checkpoints" / "latest.pt")
    assert {"actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter"} <= set(payload)
    meta = payload["skillforge"]
    assert meta["learner"] == "ppo" and meta["iteration"] == payload["iter"] == 3 and meta["env_steps"] == 48
    assert meta["config"] == yaml.safe_load((ppo_run / "config.yaml").read_text())
    assert meta["learner_config"] == meta["config"]["learner"]
    assert meta["provenance"]["versions"]["skillforge-robotics"] == skillforge.__version__
    assert meta["provenance"]["commit"] and meta["view"] == {"camera": meta["config"]["task"]["camera"]}
    assert meta["model"]["critic"]["class_name"].endswith("CNNModel") and len(meta["history"]["steps"]) == 3


# ---- resume --------------------------------------------------------------------------------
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


def test_resuming_on_other_spaces_or_another_network_is_refused_in_one_line(ppo_run, capsys):
    code = main(["run", *TINY, "learner.max_iterations=5", f"learner.resume={ppo_run}", "task.camera.width=32",
                 f"run.root={ppo_run.parents[1]}"])
    assert code == 2 and "trained on other spaces" in capsys.readouterr().err
    code = main(["run", *TINY, "learner.max_iterations=5", f"learner.resume={ppo_run}",
                 "learner.critic.hidden_dims=[64]", f"run.root={ppo_run.parents[1]}"])
    err = capsys.readouterr().err
    assert code == 2 and "was trained with another critic network" in err and err.count("\n") == 1


# ---- init from a trained policy ------------------------------------------------------------
def test_init_starts_the_actor_from_a_trained_policy_with_the_std_ppo_asks_for(ppo_run, capsys, tmp_path):
    start = read_checkpoint(ppo_run / "checkpoints" / "model_2.pt")["actor_state_dict"]
    run_dir = run_cli(capsys, *TINY, "learner.max_iterations=1", f"init={ppo_run / 'checkpoints' / 'model_2.pt'}",
                      "learner.actor.init_std=0.2", "learner.algorithm.learning_rate=1e-12", "trace=false",
                      f"run.root={tmp_path}")
    trained = read_checkpoint(run_dir / "checkpoints" / "latest.pt")["actor_state_dict"]
    weights = [k for k in start if "std" not in k and "normalizer" not in k]
    assert all(torch.allclose(start[k], trained[k], atol=1e-6) for k in weights)  # a step of 1e-12 moved nothing
    assert metric_rows(run_dir)[0]["action_std"] == pytest.approx(0.2, abs=1e-4)
    code = main(["run", *TINY, "learner.max_iterations=1", f"init={ppo_run}", "learner.actor.hidden_dims=[64]",
                 f"run.root={tmp_path / 'none'}"])
    err = capsys.readouterr().err
    assert code == 2 and "has another actor network (hidden_dims)" in err and "learner.actor.hidden_dims=[256,128]" in err
    assert not (tmp_path / "none").exists()  # refused before a run directory exists


def _distance(a: dict, b: dict) -> float:
    weights = [k for k in a if "std" not in k and "normalizer" not in k]
    return sum(float((a[k] - b[k]).pow(2).sum()) for k in weights) ** 0.5


def test_an_anchor_holds_the_actor_near_the_one_it_started_from(ppo_run, capsys, tmp_path):
    """The same seed and rate with and without ``learner.anchor_weight``: the anchored actor's mean actions stay nearer
    the initial actor's (its ``anchor`` loss, logged in both)."""
    source = ppo_run / "checkpoints" / "model_2.pt"
    start = read_checkpoint(source)["actor_state_dict"]
    ends, rows = {}, {}
    for weight in (0, 100):
        run_dir = run_cli(capsys, *TINY, "learner.max_iterations=2", f"init={source}", "learner.actor.init_std=0.3",
                          "learner.algorithm.learning_rate=3e-3", f"learner.anchor_weight={weight}", "trace=false",
                          f"run.root={tmp_path / str(weight)}")
        ends[weight] = read_checkpoint(run_dir / "checkpoints" / "latest.pt")["actor_state_dict"]
        rows[weight] = metric_rows(run_dir)
    assert rows[100][-1]["losses"]["anchor"] < 0.2 * rows[0][-1]["losses"]["anchor"]
    assert _distance(ends[0], start) > 0 and "symmetry" not in rows[100][0]["losses"]


def test_a_resumed_anchor_is_the_initial_actor_and_an_anchor_needs_one(ppo_run, capsys, tmp_path, monkeypatch):
    from skillforge.plugins.learners.ppo import training

    source = ppo_run / "checkpoints" / "model_2.pt"
    anchored = run_cli(capsys, *TINY, "learner.max_iterations=1", f"init={source}", "learner.anchor_weight=1",
                       "learner.algorithm.learning_rate=3e-3", "trace=false", f"run.root={tmp_path}")
    anchors = []
    monkeypatch.setattr(training, "attach_anchor", lambda *args: anchors.append(attach(*args)) or anchors[-1])
    run_cli(capsys, *TINY, "learner.max_iterations=2", f"init={source}", "learner.anchor_weight=1",
            f"resume={anchored}", "trace=false", f"run.root={tmp_path}")
    start = read_checkpoint(source)["actor_state_dict"]
    resumed = read_checkpoint(anchored / "checkpoints" / "latest.pt")["actor_state_dict"]
    reference = anchors[0].reference.state_dict()
    assert _distance(reference, start) == 0 and _distance(resumed, start) > 0  # the start, not where it resumed
    code = main(["run", *TINY, "learner.anchor_weight=1", f"run.root={tmp_path / 'none'}"])
    err = capsys.readouterr().err
    assert code == 2 and "set learner.init=" in err and err.count("\n") == 1
    assert not (tmp_path / "none").exists()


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



def test_resume_says_which_learner_keys_changed(ppo_run, capsys):
    run_cli(capsys, *TINY, "learner.max_iterations=4", f"resume={ppo_run}", "learner.algorithm.learning_rate=1e-4",
            "trace=false", f"run.root={ppo_run.parents[1]}")
    assert main(["run", *TINY, "learner.max_iterations=4", f"resume={ppo_run}", "learner.algorithm.learning_rate=1e-4",
                 "trace=false", f"run.root={ppo_run.parents[1]}"]) == 0
    err = capsys.readouterr().err
    assert "resuming with changed learner keys: learner.algorithm.learning_rate 0.0003 -> 0.0001" in err


def test_ppo_raises_the_return_on_reach_within_a_few_iterations(tmp_path, capsys):
    """The learning side, not the plumbing: PPO on the state with the dense reward improves the mean return within
    8 iterations (-4.5 to about -3.0 on this seed). A sign flip of the reward, or an update that does not reach the
    actor, leaves it flat or falling."""
    run = run_cli(capsys, "task=reach", "learner=ppo", "reward=negative_distance", "learner.actor.observations=[state]",
                  "task.max_steps=20", "learner.rollout_steps=400", "learner.max_iterations=8", "learner.eval_episodes=0",
                  "learner.progress=false", "trace=false", "learner.actor.hidden_dims=[64,64]",
                  "learner.critic.hidden_dims=[64,64]", "seed=3", f"run.root={tmp_path}")
    returns = [r["mean_reward"] for r in metric_rows(run)]
    assert sum(returns[-3:]) / 3 > returns[0] + 0.5, returns


def test_the_grasp_task_declares_what_ppo_trains_with_and_everything_else_sits_above_it(tmp_path):
    """task=grasp learner=ppo takes tasks/grasp/learner_defaults/ppo.yaml: its reward and keys, under the command
    line; a config file is read as written; preset=paper replaces it, preset=none leaves it out, another learner
    never sees it."""
    registry = load_plugins().registry
    cfg = compose(registry, ["task=grasp", "learner=ppo"])
    assert cfg.selection["reward"] == "shaped_lift"
    assert (cfg.task.objects.count, cfg.task.cameras.wrist, cfg.learner.actor.image_encoder) == (1, True, "keypoints")
    assert cfg.learner.algorithm.learning_rate == 5e-4
    mine = compose(registry, ["task=grasp", "learner=ppo", "reward=sparse_lift", "task.objects.count=3"])
    assert (mine.selection["reward"], mine.task.objects.count, mine.task.cameras.wrist) == ("sparse_lift", 3, True)
    stored = tmp_path / "config.yaml"
    stored.write_text(compose(registry, ["task=grasp", "learner=ppo", "preset=none"]).to_yaml())
    again = compose(registry, [f"config={stored}"])  # a run's config.yaml is a config file: it is kept as written
    assert (again.selection["reward"], again.task.objects.count, again.task.cameras.wrist) == ("sparse_lift", 5, False)
    partial = tmp_path / "partial.yaml"  # keys a file leaves out keep the components' defaults, not the declared ones
    partial.write_text("select: {task: grasp, learner: ppo}\nlearner: {max_iterations: 3}\n")
    mine = compose(registry, [f"config={partial}"])
    assert (mine.selection["reward"], mine.task.cameras.wrist, mine.learner.max_iterations) == ("sparse_lift", False, 3)
    paper = compose(registry, ["task=grasp", "preset=paper"])
    assert (paper.selection["reward"], paper.task.objects.count, paper.learner.algorithm.learning_rate) == (
        "sparse_lift", 5, 4e-4)
    dagger = compose(registry, ["task=grasp", "learner=dagger"])
    assert (dagger.selection["reward"], dagger.task.objects.count) == ("sparse_lift", 5)
