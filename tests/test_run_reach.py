"""End to end: `skillforge run task=reach learner=scripted` writes a run directory and a trace we read back."""

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import yaml

import skillforge
from skillforge.cli import main
from skillforge.tracing.reader import read_images, read_scalars, read_transforms, summarize


def run_cli(capsys, *args) -> Path:
    assert main(["run", *args]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    return Path(out[-1])  # the last stdout line is the run directory


@pytest.fixture(scope="module")
def reach_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    from skillforge.config import compose
    from skillforge.plugin_manager import load_plugins
    from skillforge.runner import Run

    plugins = load_plugins()
    registry = plugins.registry
    cfg = compose(registry, ["task=reach", "learner=scripted", "run.episodes=2", f"run.root={root}",
                             "learner.progress=false", "seed=5"])
    return Run(cfg, plugins).execute()


def test_run_directory_holds_config_trace_metrics_checkpoints_summary(reach_run):
    assert reach_run.parent.name == "reach-scripted"
    for name in ("config.yaml", "trace.rrd", "metrics.jsonl", "summary.json"):
        assert (reach_run / name).is_file(), name
    assert (reach_run / "checkpoints").is_dir()
    summary = json.loads((reach_run / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["episodes"] == 2
    assert summary["success_rate"] == 1.0  # the IK expert reaches every target
    rows = [json.loads(line) for line in (reach_run / "metrics.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in rows] == [0, 1]


def test_trace_holds_robot_link_transforms_images_and_rewards(reach_run):
    trace = reach_run / "trace.rrd"
    summary = summarize(trace)
    assert summary["episodes"] == 2 and summary["success_rate"] == 1.0
    assert "robot/link7" in summary["bodies"] and summary["cameras"] == ["overview"]
    steps, translations, quats = read_transforms(trace, "robot/link7")
    assert len(steps) == summary["steps"] and np.all(np.isfinite(translations))
    assert np.ptp(translations, axis=0).max() > 0.01  # the arm moved
    _, frames = read_images(trace, "overview")
    assert frames[0].shape == (48, 48, 3) and frames[0].dtype == np.uint8
    _, rewards = read_scalars(trace, "metrics/reward")
    assert len(rewards) == summary["steps"] and rewards.max() == 1.0
    assert summary["skill_durations"]["reach_target"]["count"] == 2


def test_inspect_json_reads_the_trace(reach_run, capsys):
    assert main(["inspect", str(reach_run), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["episodes"] == 2 and data["mean_return"] == 1.0


def test_a_run_is_repeated_from_its_config_and_never_overwrites(reach_run, capsys):
    again = run_cli(capsys, f"config={reach_run / 'config.yaml'}", "trace=false")
    assert again != reach_run and again.parent == reach_run.parent
    first = yaml.safe_load((reach_run / "config.yaml").read_text())
    second = yaml.safe_load((again / "config.yaml").read_text())
    assert second["trace"]["enabled"] is False
    first["trace"]["enabled"] = False
    assert first == second
    assert not (again / "trace.rrd").exists()
    assert (reach_run / "trace.rrd").is_file()


def test_trace_every_records_every_nth_episode(tmp_path, capsys):
    run_dir = run_cli(capsys, "task=reach", "learner=scripted", "run.episodes=3", "trace.every=2",
                      f"run.root={tmp_path}", "learner.progress=false")
    assert summarize(run_dir / "trace.rrd")["episode_indices"] == [0, 2]
    assert json.loads((run_dir / "summary.json").read_text())["episodes"] == 3


def test_reach_is_a_gymnasium_env():
    assert skillforge.__version__
    env = gymnasium.make("skillforge/Reach-v0")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs) and "success" in info
    env.close()


def test_a_nan_action_ends_the_episode_as_a_fault():
    env = gymnasium.make("skillforge/Reach-v0")
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.array([np.nan, 0, 0, 0], dtype=np.float32))
    assert terminated and info["fault"] == "non-finite action" and not info["success"]
    env.close()


def test_diverging_physics_ends_the_episode_as_a_fault(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT here
    env = gymnasium.make("skillforge/Reach-v0")
    env.reset(seed=0)
    env.unwrapped.data.qvel[:] = 1e12  # what an unstable contact does within a few steps
    _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
    assert terminated and info["fault"] == "physics diverged" and env.unwrapped.faults == {"physics diverged": 1}
    env.close()


def test_rollouts_are_deterministic_for_a_seed():
    def rollout():
        env = gymnasium.make("skillforge/Reach-v0")
        obs, _ = env.reset(seed=11)
        states = [obs["state"]]
        for _ in range(5):
            obs, *_ = env.step(np.array([0.5, -0.3, 0.2, 0.1], dtype=np.float32))
            states.append(obs["state"])
        env.close()
        return np.array(states)

    np.testing.assert_array_equal(rollout(), rollout())


def test_view_without_a_display_says_how_to_open_the_file(reach_run, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(reach_run)]) == 0
    out = capsys.readouterr().out
    assert "no display here" in out and str(reach_run / "trace.rrd") in out


def test_inspect_of_a_missing_run_is_a_one_line_error(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "nope")]) == 2
    assert "not found" in capsys.readouterr().err


def test_sigterm_ends_a_run_like_ctrl_c_and_the_summary_is_written(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "skillforge.cli", "run", "task=reach", "learner=scripted",
                             "episodes=100000", f"run.root={tmp_path}", "learner.progress=false"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not list(tmp_path.glob("reach-scripted/*/metrics.jsonl")) and time.time() < deadline:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGTERM)
    proc.communicate(timeout=60)
    (summary_file,) = tmp_path.glob("reach-scripted/*/summary.json")
    summary = json.loads(summary_file.read_text())
    error = summary_file.with_name("error.txt")
    assert summary["status"] == "interrupted" and summary["episodes"] >= 1, error.read_text() if error.exists() else summary


def test_every_view_of_a_real_runs_layout_shows_something_it_holds(reach_run):
    """The layout shipped with a real recording: each view's origin has entities under it."""
    from rerun.chunk import RrdReader

    from skillforge.tracing import entities as ent

    reader = RrdReader(reach_run / "trace.rrd")
    entities = {ent.relative(str(chunk.entity_path)) for chunk in reader.stream()}
    origins: set[str] = set()
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            if "ViewBlueprint:space_origin" in batch.schema.names:
                origins.update(o[0] for o in batch.column("ViewBlueprint:space_origin").to_pylist())
    assert {"world", "world/cameras/overview/image", "metrics/actions", "metrics/robot", "spans"} <= origins
    for origin in origins:
        root = origin.strip("/")
        assert not root or any(e == root or e.startswith(root + "/") for e in entities), origin
