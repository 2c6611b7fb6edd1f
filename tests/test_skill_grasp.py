"""Composed skills on the grasp task: a scripted IK pick with a retry fallback, and a policy skill."""

import json
from pathlib import Path

import pytest

from skillforge.cli import main
from skillforge.tracing.reader import read_skill_spans

PICK_TO_BIN = ("retry(open_gripper > move_to(above=nearest, height=0.1) > move_to(above=nearest, height=0.0) > "
               "close_gripper(require_object=true) > lift(0.2), n=2) > place(at=bin, height=0.05) > retreat(0.1)")


def run(capsys, *args) -> tuple[Path, dict]:
    assert main(["run", *args, "learner.progress=false"]) == 0
    run_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    return run_dir, json.loads((run_dir / "summary.json").read_text())


def test_scripted_pick_into_the_bin_with_a_retry(tmp_path, capsys):
    run_dir, summary = run(capsys, "task=grasp", "task.tray.bin=true", "learner=skills", f"skills={PICK_TO_BIN}",
                           "learner.success=in_bin", "episodes=3", "seed=0", f"run.root={tmp_path}")
    assert summary["success_rate"] >= 2 / 3  # the expert's grasp point; most picks land in the bin
    spans = read_skill_spans(run_dir / "trace.rrd")
    assert any(s["path"].endswith("/retry/try1/sequence/4/lift") for s in spans)
    assert {s["skill"] for s in spans} >= {"retry", "move_to", "close_gripper", "lift", "place", "retreat"}


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A one-iteration ppo run at the task's default camera (preset=none: not the views the task declares for ppo):
    an untrained policy, but a real checkpoint."""
    root = tmp_path_factory.mktemp("trained")
    assert main(["run", "task=grasp", "learner=ppo", "preset=none", "learner.num_envs=1", "learner.rollout_steps=20",
                 "learner.max_iterations=1", "learner.eval_episodes=0", "learner.subprocess_envs=false",
                 "learner.progress=false", "trace=false", f"run.root={root}"]) == 0
    (summary,) = root.rglob("summary.json")
    return summary.parent


def test_a_policy_skill_hands_over_to_ik_skills(trained, tmp_path, capsys):
    run_dir, summary = run(capsys, "task=grasp", "task.tray.bin=true", "learner=skills",
                           f"skills=policy(checkpoint={trained}) > place(at=bin, height=0.05)",
                           "learner.success=composition", "episodes=1", f"run.root={tmp_path}")
    spans = {s["skill"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert spans["policy"]["duration_steps"] >= 1
    # an untrained policy rarely grasps; either way the composition ends with a reason
    assert spans["policy"]["outcome"] in {"success", "failure"} and spans["policy"]["reason"]
    assert summary["composition_outcomes"][0] in {"success", "failure"}


def test_a_policy_skill_refuses_a_camera_it_was_not_trained_with(trained, tmp_path, capsys):
    args = ["run", "task=grasp", "task.cameras.distance=0.66", "learner=skills", "episodes=1",
            "learner.progress=false", f"run.root={tmp_path}"]
    assert main([*args, f"skills=policy(checkpoint={trained})"]) != 0
    error = capsys.readouterr().err
    assert "task.cameras.distance=0.66" in error and "pass task.cameras.distance=0.85" in error
    assert main([*args, f"skills=policy(checkpoint={trained}, check_view=false)"]) == 0  # on the user's word


def test_a_policy_skill_refuses_a_task_without_the_keys_its_file_is_deployed_with(trained, tmp_path, capsys):
    """export.py --task: eval builds the task from the file's config; a skills run from the command line, so the
    deployment key must be passed there (pretrained:grasp closes at 15.5 mm, the task's default is 18)."""
    from skillforge.plugins.learners.policies.export import main as export_main

    deployed = tmp_path / "deployed.pt"
    assert export_main([str(trained), str(deployed), "--task", "actions.grasp_height=0.0155"]) == 0
    capsys.readouterr()
    args = ["run", "task=grasp", "learner=skills", "episodes=1", "learner.progress=false", f"run.root={tmp_path}"]
    assert main([*args, f"skills=policy(checkpoint={deployed})"]) != 0
    error = capsys.readouterr().err
    assert "task.actions.grasp_height=0.0155" in error and "task.actions.grasp_height=0.018" in error
    assert main([*args, "task.actions.grasp_height=0.0155", f"skills=policy(checkpoint={deployed})"]) == 0
    assert main([*args, f"skills=policy(checkpoint={deployed}, check_deployed=false)"]) == 0  # on the user's word
    from skillforge.plugins.skills.builtin import deployed_mismatch

    assert deployed_mismatch({"task.a.b": {"value": [1, 2]}}, {"a": {"b": (1, 2)}}) == {}  # a stored list is a tuple
    assert deployed_mismatch({"task.a.b": {"value": 3}}, {"a": {"b": 4}}) == {"task.a.b": (3, 4)}


def test_a_policy_skill_refuses_a_task_whose_actions_mean_other_motions(trained, tmp_path, capsys):
    """The task's acting_keys scale and frame the actions: under another move_scale the policy acts, but not as it
    learned to, so the skill names the training run's value."""
    args = ["run", "task=grasp", "learner=skills", "episodes=1", "learner.progress=false", f"run.root={tmp_path}"]
    assert main([*args, "task.actions.move_scale=0.04", f"skills=policy(checkpoint={trained})"]) != 0
    error = capsys.readouterr().err
    assert "task.actions.move_scale=0.05" in error and "task.actions.move_scale=0.04" in error
    assert main([*args, "task.actions.move_scale=0.04", f"skills=policy(checkpoint={trained}, check_acting=false)"]) == 0
    from skillforge.plugins.skills.builtin import acting_mismatch

    trained_task = {"max_steps": 20, "actions": {"move_scale": 0.05, "frame": "tool"}, "views": {"names": ["a"]}}
    now = {"max_steps": 80, "actions": {"move_scale": 0.05, "frame": "world"}, "views": {"names": ["b"]}}
    assert acting_mismatch(trained_task, now, ("actions", "max_steps")) == {
        "task.actions.frame": ("tool", "world"), "task.max_steps": (20, 80)}  # a view is not an acting key
    assert acting_mismatch({}, now, ("actions",)) == {}  # a file without a config: nothing to compare


def test_every_acting_key_a_task_declares_is_a_key_of_its_config():
    """A misspelt acting key would compare nothing and let a policy act under other scales unnoticed."""
    from dataclasses import asdict

    from skillforge.plugins.skills.builtin import _MISSING, _lookup
    from skillforge.tasks.grasp.config import GraspConfig
    from skillforge.tasks.grasp.env import GraspEnv
    from skillforge.tasks.tile.config import TileTaskConfig
    from skillforge.tasks.tile.env import TileEnv

    for env_cls, config in ((GraspEnv, GraspConfig()), (TileEnv, TileTaskConfig())):
        assert env_cls.acting_keys
        for key in env_cls.acting_keys:
            assert _lookup(asdict(config), key) is not _MISSING, (env_cls.__name__, key)


FALLBACK_PICK = ("(open_gripper > move_to(above=nearest, height=0.1, yaw_offset=1.5708) > "
                 "move_to(above=nearest, height=0.0, yaw_offset=1.5708) > close_gripper(require_object=true) > lift(0.2)) | "
                 "(open_gripper > move_to(above=nearest, height=0.1) > move_to(above=nearest, height=0.0) > "
                 "close_gripper(require_object=true) > lift(0.2))")


def test_a_failed_grasp_falls_back_to_a_grasp_at_another_pose(tmp_path, capsys):
    """The first attempt closes the jaw along the tool (turned 90 degrees from the expert's pose) and
    mostly fails on long tools; the fallback then grasps across it. Eight episodes: in the first four
    the two fallbacks lift one on mujoco 4.0.1 and none on 4.1.0; in all eight, three of four and two of four."""
    run_dir, summary = run(capsys, "task=grasp", "learner=skills", f"skills={FALLBACK_PICK}", "episodes=8",
                           "learner.success=composition", f"run.root={tmp_path}", "task.objects=tools",
                           "task.objects.count=1")
    spans = read_skill_spans(run_dir / "trace.rrd")
    first_failed = [s for s in spans if s["path"].endswith("/fallback/0/sequence") and s["outcome"] == "failure"]
    second = [s for s in spans if s["path"].endswith("/fallback/1/sequence")]
    assert len(second) == len(first_failed) >= 1  # the other pose runs exactly when the first attempt failed
    assert any(s["outcome"] == "success" for s in second)


def test_a_skills_run_repeats_exactly_for_its_seed(tmp_path, capsys):
    """The same expression, config and seed on the same machine: the same episodes, step for step."""
    def episodes(root):
        run_dir, _ = run(capsys, "task=grasp", "learner=skills", "skills=move_to(above=nearest, height=0.0) > "
                         "close_gripper > lift(0.1)", "episodes=2", "seed=4", "trace=false", f"run.root={root}")
        rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
        return [{k: v for k, v in r.items() if "time" not in k and not k.endswith("_s")} for r in rows]

    first = episodes(tmp_path / "a")
    assert first and first == episodes(tmp_path / "b")
