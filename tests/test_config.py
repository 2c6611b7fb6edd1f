import pytest
import yaml

from skillforge import ConfigError, UnknownComponentError
from skillforge.config import compose, describe
from skillforge.plugin_manager import load_plugins


@pytest.fixture(scope="module")
def registry():
    return load_plugins().registry


def test_defaults_come_from_the_task_and_overrides_reach_every_section(registry):
    cfg = compose(registry, ["task=reach", "learner=scripted", "task.max_steps=7", "robot.base_pos=[0,0,0.1]",
                             "seed=3", "trace.every=2", "run.episodes=4"])
    assert cfg.selection == {"task": "reach", "learner": "scripted", "robot": "iiwa14", "reward": None}
    assert cfg.task.max_steps == 7 and cfg.task.camera.width == 48
    assert cfg.robot.base_pos == (0.0, 0.0, 0.1)
    assert (cfg.seed, cfg.trace.every, cfg.run.episodes) == (3, 2, 4)


def test_trace_false_is_shorthand_for_trace_enabled(registry):
    assert compose(registry, ["task=reach", "learner=scripted", "trace=false"]).trace.enabled is False


def test_unknown_key_suggests_the_closest_valid_keys(registry):
    with pytest.raises(ConfigError, match=r"unknown config key 'task.max_step'.*task\.max_steps"):
        compose(registry, ["task=reach", "learner=scripted", "task.max_step=5"])


def test_wrong_type_names_key_expected_type_and_value(registry):
    with pytest.raises(ConfigError, match=r"task.max_steps=many: expected int, got 'many'"):
        compose(registry, ["task=reach", "learner=scripted", "task.max_steps=many"])


def test_unknown_component_lists_what_exists(registry):
    with pytest.raises(UnknownComponentError, match="unknown task 'grsp'.*available: .*reach"):
        compose(registry, ["task=grsp", "learner=scripted"])


def test_missing_task_says_how_to_choose(registry):
    with pytest.raises(ConfigError, match="no task given; add task=NAME"):
        compose(registry, ["learner=scripted"])


def test_override_without_equals_is_rejected(registry):
    with pytest.raises(ConfigError, match="must look like key=value"):
        compose(registry, ["task=reach", "learner=scripted", "seed"])


def test_a_written_config_reloads_to_the_same_config(registry, tmp_path):
    cfg = compose(registry, ["task=reach", "learner=scripted", "task.success_radius=0.03", "seed=9"])
    (tmp_path / "config.yaml").write_text(cfg.to_yaml())
    again = compose(registry, [f"config={tmp_path / 'config.yaml'}"])
    assert again.to_dict() == cfg.to_dict()
    tweaked = compose(registry, [f"config={tmp_path}", "seed=10"])
    assert tweaked.seed == 10 and tweaked.task.success_radius == 0.03


def test_config_file_errors_name_the_file(registry, tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        compose(registry, [f"config={tmp_path / 'nope.yaml'}"])
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"task": {}}))
    with pytest.raises(ConfigError, match="no 'select' section"):
        compose(registry, [f"config={tmp_path / 'bad.yaml'}"])


def test_show_prints_every_field_with_its_help(registry):
    text = describe(compose(registry, ["task=reach", "learner=scripted", "task.max_steps=9"]))
    assert "max_steps: 9  # int: steps before an episode is truncated (default 50)" in text
    assert "task:  # task 'reach'" in text and "trace:" in text and "robot:" in text


def test_a_group_takes_a_bare_value_for_the_field_it_declares(registry):
    cfg = compose(registry, ["task=grasp", "learner=scripted", "task.objects=tools", "task.objects.count=2"])
    assert (cfg.task.objects.set, cfg.task.objects.count) == ("tools", 2)


def test_a_grasp_config_written_before_the_groups_reads_in_todays_layout(registry, tmp_path):
    old = {"select": {"task": "grasp", "learner": "scripted"}, "seed": 4,
           "task": {"num_objects": 1, "camera_distance": 0.66, "cameras": 2, "bin": True, "lift_to": 0.4}}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(old))
    cfg = compose(registry, [f"config={tmp_path}"])
    task = cfg.task
    assert (task.objects.count, task.cameras.distance, task.cameras.count, task.tray.bin) == (1, 0.66, 2, True)
    assert task.lift.end_height == 0.4 and cfg.seed == 4


def test_learners_declare_their_own_top_level_shorthands(registry):
    assert compose(registry, ["task=reach", "learner=skills", "skills=open_gripper"]).learner.skills == "open_gripper"
    assert compose(registry, ["task=reach", "learner=ppo", "resume=somewhere"]).learner.resume == "somewhere"
    with pytest.raises(ConfigError, match="unknown config key 'skills'"):
        compose(registry, ["task=reach", "learner=ppo", "skills=open_gripper"])  # the shorthand is the skills learner's


def test_show_lists_the_capabilities_a_task_implements(capsys):
    from skillforge.cli import main

    assert main(["show", "task=reach", "learner=scripted"]) == 0
    out = capsys.readouterr().out
    assert "expert: yes  # ExpertTask" in out and "evaluation_cases: no" in out and "skill_control: yes" in out
    assert main(["show", "task=grasp", "learner=scripted"]) == 0
    assert "evaluation_cases: yes" in capsys.readouterr().out


def test_show_prints_a_shipped_policys_card_with_its_learner_provenance_and_table(capsys):
    from skillforge.cli import main

    assert main(["show", "pretrained:grasp"]) == 0
    out = capsys.readouterr().out
    assert "learner: dagger" in out and "members: 6" in out and "commit:" in out
    assert "| cordless_drill | drill | 100 | 78.0% |" in out
    assert "task.actions.grasp_height: {value: 0.0155, trained_with: 0.018}" in out  # closes lower than trained
    assert "runs with (the training config, deployed_with applied):" in out


def test_evaluation_puts_a_tasks_training_aids_back_to_their_defaults(registry):
    """A policy trained on a fixed pool of contexts and easier starts is judged on fresh contexts from the start."""
    from skillforge.config import without_learner

    trained = compose(registry, ["task=tile", "learner=ppo", "task.context_pool=48", "task.start_spread=1.0",
                                 "task.max_steps=80"]).to_dict()
    judged = compose(registry, [], base_config=without_learner(trained, registry), need_learner=False).to_dict()
    assert judged["select"]["learner"] is None
    assert judged["task"]["context_pool"] == 0 and judged["task"]["start_spread"] == 0.0
    assert judged["task"]["max_steps"] == 80  # the task itself is kept
    assert without_learner(trained)["task"]["context_pool"] == 48  # without the registry nothing is known
