"""Compositions run on a real task env and every skill shows up as a span in the recording."""

import json

from skillforge.cli import main
from skillforge.tracing.reader import read_skill_spans


def run(capsys, tmp_path, skills, *extra):
    assert main(["run", "task=reach", "learner=skills", f"skills={skills}", f"run.root={tmp_path}", "episodes=1",
                 "learner.progress=false", *extra]) == 0
    from pathlib import Path

    run_dir = Path(capsys.readouterr().out.strip().splitlines()[-1])
    return run_dir, json.loads((run_dir / "summary.json").read_text())


def test_a_sequence_reaches_the_target_and_each_skill_is_a_nested_span(tmp_path, capsys):
    run_dir, summary = run(capsys, tmp_path, "move_to(above=target, height=0) > open_gripper")
    assert summary["composition_outcomes"] == ["success"] and summary["success_rate"] == 1.0
    spans = {s["path"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert set(spans) == {"ep0/sequence", "ep0/sequence/0/move_to", "ep0/sequence/1/open_gripper"}
    move = spans["ep0/sequence/0/move_to"]
    assert move["outcome"] == "success" and move["duration_steps"] > 0 and "mm" in move["reason"]
    assert spans["ep0/sequence"]["duration_steps"] == move["duration_steps"] + spans["ep0/sequence/1/open_gripper"]["duration_steps"]


def test_fallback_moves_on_when_the_first_alternative_fails(tmp_path, capsys):
    run_dir, summary = run(capsys, tmp_path, "close_gripper(require_object=true) | open_gripper")
    assert summary["composition_outcomes"] == ["success"]
    spans = {s["path"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert spans["ep0/fallback/0/close_gripper"]["outcome"] == "failure"
    assert spans["ep0/fallback/0/close_gripper"]["reason"] == "jaws closed on nothing"
    assert spans["ep0/fallback"]["reason"] == "alternative 2 (open_gripper) succeeded"


def test_retry_gives_up_after_n_attempts_with_the_last_reason(tmp_path, capsys):
    run_dir, summary = run(capsys, tmp_path, "retry(close_gripper(require_object=true) > open_gripper, n=2)")
    assert summary["composition_outcomes"] == ["failure"]
    spans = {s["path"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert {"ep0/retry/try1/sequence", "ep0/retry/try2/sequence"} <= set(spans)
    assert spans["ep0/retry"]["reason"].startswith("failed 2 attempts; last: close_gripper (step 1) failure")


def test_a_bad_skill_fails_before_any_run_directory_exists(tmp_path, capsys):
    assert main(["run", "task=reach", "learner=skills", "skills=move_to(above=target) > lfit", f"run.root={tmp_path}"]) == 2
    assert "unknown skill 'lfit'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_wait_holds_still_for_its_simulated_seconds(tmp_path, capsys):
    run_dir, summary = run(capsys, tmp_path, "wait(0.5)")  # reach's control period is 0.05 s
    (span,) = [s for s in read_skill_spans(run_dir / "trace.rrd") if s["skill"] == "wait"]
    assert span["outcome"] == "success" and span["duration_steps"] == 10 and span["reason"] == "held 0.50 s"


def test_repeat_until_a_task_quantity_stops_when_it_holds(tmp_path, capsys):
    run_dir, summary = run(capsys, tmp_path, "repeat_until(move_to(above=target, height=0), until=distance<0.02, max=3)")
    spans = {s["path"]: s for s in read_skill_spans(run_dir / "trace.rrd")}
    assert spans["ep0/repeat_until"]["reason"] == "condition met after 1 round(s)"
    assert spans["ep0/repeat_until/until1/condition"]["reason"].startswith("distance = ")
    run_dir, summary = run(capsys, tmp_path, "repeat_until(wait(0.05), until=distance<0, max=2)")
    assert summary["composition_outcomes"] == ["timeout"]


def test_success_task_is_the_tasks_own_check_whatever_the_composition_did(tmp_path, capsys):
    _, summary = run(capsys, tmp_path, "move_to(above=target, height=0) > close_gripper(require_object=true)",
                     "learner.success=task")
    assert summary["composition_outcomes"] == ["failure"] and summary["success_rate"] == 1.0
    _, summary = run(capsys, tmp_path, "move_to(above=target, height=0) > close_gripper(require_object=true)")
    assert summary["success_rate"] == 0.0  # the default, both, also needs the composition


def test_locate_knows_only_the_names_the_task_declares(tmp_path, capsys):
    """The reach scene has a body called 'ground'; only the task's declared locations count."""
    assert main(["run", "task=reach", "learner=skills", "skills=move_to(above=ground)", f"run.root={tmp_path}",
                 "episodes=1", "learner.progress=false"]) == 2
    assert "task 'reach' has nothing called 'ground' to locate; known: target" in capsys.readouterr().err
