"""The CLI lists plugins and components, and a broken third-party plugin does not take it down."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest


def skillforge(*args, env_extra=None, check=True):
    env = {**os.environ, **(env_extra or {})}
    proc = subprocess.run([sys.executable, "-m", "skillforge.cli", *args], capture_output=True, text=True,
                          env=env, timeout=120, check=False)
    if check and proc.returncode != 0:
        raise AssertionError(f"skillforge {' '.join(args)} failed: {proc.stderr}")
    return proc


@pytest.fixture(scope="module")
def broken_plugin_path(tmp_path_factory) -> Path:
    """A plugin installed the way pip lays one out: a module plus a dist-info with an entry point."""
    root = tmp_path_factory.mktemp("site")
    (root / "sf_broken_plugin.py").write_text("raise ImportError('needs the frobnicator package')\n")
    dist = root / "sf_broken_plugin-0.3.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: sf-broken-plugin\nVersion: 0.3\n")
    (dist / "entry_points.txt").write_text("[skillforge]\nbrokentask = sf_broken_plugin\n")
    return root


def test_plugins_lists_builtins_with_their_distribution():
    rows = json.loads(skillforge("plugins", "--json").stdout)
    by_name = {row["name"]: row for row in rows}
    assert {"iiwa14", "reach", "scripted", "rewards"} <= set(by_name)
    assert by_name["reach"]["registers"] == ["task:reach"]
    assert by_name["reach"]["distribution"].startswith("skillforge-robotics")
    assert all(row["status"] == "ok" for row in rows)


def test_list_tasks_shows_description_and_source():
    out = skillforge("list", "tasks").stdout
    assert "reach" in out and "move the tool centre point" in out and "skillforge-robotics" in out


def test_a_broken_plugin_is_reported_in_one_line_and_the_others_still_load(broken_plugin_path):
    env = {"PYTHONPATH": str(broken_plugin_path)}
    out = skillforge("plugins", env_extra=env).stdout
    broken = [line for line in out.splitlines() if line.startswith("brokentask")]
    assert broken == [("brokentask  BROKEN  sf_broken_plugin (sf-broken-plugin 0.3): "
                       "ImportError: needs the frobnicator package")]
    assert "reach  ok" in out
    assert "reach" in skillforge("list", "tasks", env_extra=env).stdout


def test_running_what_the_broken_plugin_provides_fails_at_once_with_its_error(broken_plugin_path):
    proc = skillforge("run", "task=brokentask", "learner=scripted", env_extra={"PYTHONPATH": str(broken_plugin_path)},
                      check=False)
    assert proc.returncode == 2
    assert "needs the frobnicator package" in proc.stderr
    assert proc.stderr.strip().count("\n") == 0  # one line, no traceback


def test_bad_override_is_one_line_error(tmp_path):
    proc = skillforge("run", "task=reach", "learner=scripted", "task.max_step=3", f"run.root={tmp_path}", check=False)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: unknown config key 'task.max_step'")
    assert not any(tmp_path.iterdir())  # nothing written for a bad config


def test_block_env_var_skips_a_plugin():
    out = skillforge("plugins", env_extra={"SKILLFORGE_BLOCK_PLUGINS": "scripted"}).stdout
    assert "scripted" not in out and "reach" in out


def test_show_prints_the_resolved_config():
    out = skillforge("show", "task=reach", "learner=scripted", "seed=4").stdout
    assert "seed: 4" in out and "success_radius: 0.02" in out and "# float:" in out


def test_overrides_may_follow_a_subcommands_options():
    """``eval RUN --json trials=100`` reads as ``eval RUN trials=100 --json``; an unknown option is still refused."""
    from skillforge.cli import parse_command_line

    args = parse_command_line(["eval", "pretrained:grasp", "task.objects=tools", "--json", "trials=5", "record=0"])
    assert args.json and args.source == "pretrained:grasp"
    assert args.overrides == ["task.objects=tools", "trials=5", "record=0"]
    with pytest.raises(SystemExit):
        parse_command_line(["eval", "pretrained:grasp", "--json", "--trials", "5"])
    with pytest.raises(SystemExit):
        parse_command_line(["inspect", "RUN", "extra"])
