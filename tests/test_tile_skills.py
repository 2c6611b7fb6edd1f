"""The tile skills compose with the built-ins: pick_tile hands the learned segment over, retreat goes down."""

import json
from pathlib import Path

import numpy as np

from skillforge.cli import main
from skillforge.plugin_manager import load_plugins
from skillforge.skills.executor import SkillExecutor
from skillforge.skills.parser import parse_skills
from skillforge.testing import make_env
from skillforge.tracing.reader import read_skill_spans


def test_pick_tile_carries_the_tile_under_the_cell_and_starts_the_segment_there():
    env = make_env("tile", "task.release=at_end", "task.max_steps=80", "task.views.render=false")
    task = env.unwrapped
    env.reset(seed=4)
    executor = SkillExecutor(env)
    outcome = executor.run(parse_skills("pick_tile", load_plugins()))
    assert outcome.result.ok, outcome.result.reason
    tile_pos, tile_rot = task.world.tile_pose(task.data)
    assert task.suction_on and task.in_segment and task.step_count == 0
    assert tile_pos[2] < task.layout.cell_center(task.config)[2] and np.degrees(np.arccos(tile_rot[2, 2])) > 20
    outcome = executor.run(parse_skills("retreat(0.03)", load_plugins()))
    assert outcome.result.ok and outcome.result.reason == "down 0.03 m", outcome.result.reason  # the tile's way away
    tcp = task.tcp_pos()
    outcome = executor.run(parse_skills("release > retreat(0.1)", load_plugins()))
    assert not outcome.result.ok  # let go under the cell, the tile falls: never installed
    assert task.tcp_pos()[2] < tcp[2] - 0.05  # release backed off and retreat went on, down


def test_a_skills_run_traces_the_tile_spans(tmp_path, capsys):
    assert main(["run", "task=tile", "learner=skills", "skills=pick_tile > release(max_steps=5)", "run.episodes=1",
                 "seed=4", "learner.progress=false", f"run.root={tmp_path}"]) == 0
    run_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    spans = {s["skill"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert spans["pick_tile"]["outcome"] == "success" and spans["release"]["outcome"] == "timeout"
    assert json.loads((run_dir / "summary.json").read_text())["episodes"] == 1
