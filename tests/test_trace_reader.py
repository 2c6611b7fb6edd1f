"""Reading a trace back: summaries, sampled episodes, skill spans, and clear errors for bad files."""

from __future__ import annotations

import numpy as np
import pytest
from trace_scene import TRACED, make_run, simulate

from skillforge.errors import RunDirectoryError
from skillforge.tracing.reader import read_entity, read_images, read_skill_spans, read_transforms, summarize
from skillforge.tracing.rerun_tracer import RerunTracer


@pytest.fixture
def traced_run(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=4, steps=6, skills=True)
    return run, truth


def test_summary_counts_episodes_success_and_returns(traced_run):
    run, truth = traced_run
    summary = summarize(run.trace_path)
    assert summary["episodes"] == 4 and summary["episode_indices"] == [0, 1, 2, 3]
    assert summary["success_rate"] == pytest.approx(0.5)
    assert summary["mean_return"] == pytest.approx(np.mean(list(truth.returns.values())))
    assert summary["steps"] == 24
    assert summary["bodies"] == sorted(TRACED)
    assert summary["cameras"] == ["front"]


def test_every_two_records_half_the_episodes_and_only_their_steps(tmp_path):
    run = make_run(tmp_path, RerunTracer(), every=2)
    truth = simulate(run, episodes=4, steps=5, skills=True)
    summary = summarize(run.trace_path)
    assert summary["episode_indices"] == [0, 2]
    assert summary["steps"] == 10
    assert summary["success_rate"] == 1.0
    assert summary["mean_return"] == pytest.approx((truth.returns[0] + truth.returns[2]) / 2)
    recorded = list(range(5)) + list(range(10, 15))
    assert read_transforms(run.trace_path, "tool")[0].tolist() == recorded
    assert read_images(run.trace_path, "front")[0].tolist() == recorded
    assert {span["episode"] for span in summary["skills"]} == {0, 2}


def test_skill_spans_are_reconstructed_with_outcome_and_reason(traced_run):
    run, _ = traced_run
    spans = summarize(run.trace_path)["skills"]
    assert [(s["skill"], s["episode"]) for s in spans[:4]] == [("reach", 0), ("grasp", 0), ("reach", 1), ("grasp", 1)]
    failed = spans[3]
    assert failed == {
        "skill": "grasp", "path": "ep0/sequence/1/grasp", "outcome": "failure", "reason": "object slipped",
        "duration_steps": 2, "duration_s": pytest.approx(0.02), "start_step": 10, "end_step": 12, "episode": 1,
    }  # fmt: skip
    assert spans[0]["reason"] == "" and spans[0]["outcome"] == "success"
    assert read_skill_spans(run.trace_path) == spans


def test_skill_durations_aggregate_per_skill(traced_run):
    run, _ = traced_run
    durations = summarize(run.trace_path)["skill_durations"]
    assert durations["reach"] == {"count": 4, "mean_s": pytest.approx(0.04), "mean_steps": 4.0}
    assert durations["grasp"] == {"count": 4, "mean_s": pytest.approx(0.02), "mean_steps": 2.0}


def test_read_entity_returns_rows_in_step_order_without_wall_clock(traced_run):
    run, _ = traced_run
    rows = [r for r in read_entity(run.trace_path, "metrics/reward") if not r["_static"]]  # static: its name
    assert [row["step"] for row in rows] == list(range(24))
    assert "log_time" not in rows[0] and rows[0]["Scalars:scalars"] == [0.0]
    assert read_entity(run.trace_path, "no/such/entity") == []


def test_missing_file_is_a_run_directory_error(tmp_path):
    missing = tmp_path / "trace.rrd"
    with pytest.raises(RunDirectoryError, match="no trace file") as err:
        summarize(missing)
    assert str(missing) in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("damage", ["garbage", "truncated"])
def test_corrupt_file_is_a_run_directory_error(traced_run, tmp_path, damage):
    run, _ = traced_run
    broken = tmp_path / "broken.rrd"
    content = run.trace_path.read_bytes()
    broken.write_bytes(b"not a recording" if damage == "garbage" else content[: len(content) // 2])
    with pytest.raises(RunDirectoryError, match="not a complete Rerun recording") as err:
        summarize(broken)
    assert str(broken) in str(err.value) and "\n" not in str(err.value)
