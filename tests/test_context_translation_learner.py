"""``learner=context_translation`` end to end on real demonstrations: it films, trains, keeps the best validated
checkpoint, ends with a held-out table whose baselines are judged on the same trials, traces training pictures to
Rerun, and its translator evaluates itself through ``skillforge eval``. Tiny sizes: this pins behaviour, not
quality (docs/RESULTS.md has the numbers)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skillforge.cli import main
from skillforge.plugins.learners.context_translation.evaluation import Judged, Sources, Targets, judge_view
from skillforge.testing import run_cli


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("ct")
    run_dir = run_cli("task=tile", "learner=context_translation", "learner.demos_n=3", "learner.demos_validation=1",
                      "learner.train.steps=4", "learner.validate_every=2", "learner.train.log_every=2",
                      "learner.eval_contexts=2", "learner.workers=0", "learner.progress=false", f"run.root={root}")
    return run_dir, root


def test_a_run_trains_validates_and_ends_with_a_held_out_table(run):
    run_dir, _ = run
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["train_demos"] == 2
    assert summary["best_step"] in (2, 4) and (run_dir / "checkpoints" / "translator.pt").is_file()
    result = json.loads((run_dir / "eval" / "eval.json").read_text())
    assert result["contexts"] == 2 and result["sources"] == 4  # 2 demos x 2 views into 2 contexts x 2 views
    assert set(result["per_view"]) == {"iso", "bottom"} and result["per_view"]["iso"]["trials"] == 8
    assert set(result["baselines"]) == {"source_untranslated", "target_first_frame", "ground_truth"}
    assert result["baselines"]["target_first_frame"]["success_rate"] == 0.0  # the tile never moved
    assert result["baselines"]["ground_truth"]["success_rate"] == 1.0  # the judge reads real installations
    for picture in ("grid.png", "threshold.png"):
        assert (run_dir / "eval" / picture).stat().st_size > 1000
    rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    assert any("translation" in r for r in rows) and any("validation" in r for r in rows)


def test_hook_training_log_puts_the_four_training_pictures_and_the_loss_curves_in_the_trace(run):
    run_dir, _ = run
    from skillforge.tracing import entities as ent
    from skillforge.tracing.reader import read_scalars, read_training_images

    trace = run_dir / "trace.rrd"
    for name in ("source", "target_first_frame", "translation", "ground_truth"):
        steps, pictures = read_training_images(trace, name)
        assert steps.tolist() == [1, 2, 4] and pictures[0].shape == (48, 4 * 48, 3)  # four examples side by side
    steps, losses = read_scalars(trace, "training/curves/losses/translation", ent.TRAIN_TIMELINE)
    assert steps.tolist() == [1, 2, 4] and np.all(np.isfinite(losses))
    steps, success = read_scalars(trace, "training/curves/validation/success", ent.TRAIN_TIMELINE)
    assert steps.tolist() == [2, 4] and np.all((success >= 0) & (success <= 1))


def test_the_translator_evaluates_itself_through_skillforge_eval(run, capsys):
    run_dir, root = run
    capsys.readouterr()
    assert main(["eval", str(run_dir), "contexts=2", "workers=0", f"root={root}", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    again = json.loads((run_dir / "eval" / "eval.json").read_text())
    assert set(result["per_view"]) == {"iso", "bottom"} and result["seed"] == 10_000
    assert {"success_rate", "trials", "ci95"} <= set(result["per_view"]["bottom"])
    # the same seed films the same held-out contexts the run ended with: the same table
    assert result["methods"] == again["methods"]


def test_a_learner_without_demos_on_a_task_that_cannot_demonstrate_is_refused_before_a_run(tmp_path, capsys):
    assert main(["run", "task=reach", "learner=context_translation", f"run.root={tmp_path}"]) != 0
    assert "learner.demos=DATASET" in capsys.readouterr().err
    assert not any(tmp_path.rglob("config.yaml"))  # no run directory was written


def test_success_needs_the_tile_to_end_on_the_cell_having_started_elsewhere():
    judged = Judged(final_distance=np.array([[0.5, 0.5, 9.0]]), first_distance=np.array([[9.0, 0.5, 9.0]]),
                    cell_found=np.array([True]))
    assert judged.success(3.0).tolist() == [[True, False, False]]


def test_a_target_without_a_visible_cell_fails_every_method():
    blank = np.full((1, 48, 48, 3), 128, np.uint8)
    sources = Sources(first=blank, final=blank, views=["iso"], ids=["demo_0000"])
    judged = judge_view(Targets(view="iso", first=blank, final=blank), sources, lambda a, b, c: (a, b))
    assert all(not j.success(100.0).any() and not j.cell_found.any() for j in judged.values())


def test_a_known_target_cell_is_judged_where_the_simulator_puts_it_even_where_no_cell_shows():
    """learner.judge.cell=known: with several empty cells (task.grid.open_beyond) the frame cannot say which one is
    the target, so the judge takes the target's projected centre instead of detecting it."""
    first = np.full((1, 48, 48, 3), 128, np.uint8)  # no empty cell to detect
    final = np.full((1, 48, 48, 3), 220, np.uint8)
    final[0, 10:22, 20:32] = (230, 60, 200)  # the tile, centred at (26, 16)
    sources = Sources(first=first, final=final, views=["iso"], ids=["demo_0000"])
    on, off = (Targets(view="iso", first=first, final=final, cells=np.array([c])) for c in ([26.5, 16.0], [40.0, 40.0]))
    identity = lambda a, b, c: (a, b)
    assert judge_view(on, sources, identity)["translator"].success(3.0).tolist() == [[True]]
    assert judge_view(off, sources, identity)["translator"].success(3.0).tolist() == [[False]]
    assert not judge_view(Targets(view="iso", first=first, final=final), sources, identity)["translator"].cell_found.any()


def test_an_open_grid_with_the_papers_judge_is_refused_before_a_run(tmp_path, capsys):
    args = ["run", "task=tile", "learner=context_translation", "task.grid.open_beyond=true", f"run.root={tmp_path}"]
    assert main(args) != 0
    assert "learner.judge.cell=known" in capsys.readouterr().err
    assert not any(tmp_path.rglob("config.yaml"))


def test_the_shipped_translator_still_installs_tiles_in_held_out_contexts(tmp_path, capsys):
    """A slice of docs/RESULTS.md's table: the first 2 of its 20 held-out contexts (seed 10000), every view."""
    capsys.readouterr()
    assert main(["eval", "pretrained:tile-translator", "task=tile", "contexts=2", "workers=0", f"root={tmp_path}",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["sources"] == 110 and result["contexts"] == 2  # 55 demos x 2 views, into 2 contexts x 2 views
    assert result["success_rate"] >= 0.9 and min(r["success_rate"] for r in result["per_view"].values()) >= 0.85
    assert result["success_rate"] > result["baselines"]["source_untranslated"]["success_rate"] + 0.4


def test_a_dataset_of_another_task_or_a_broken_one_is_refused_before_a_run(run, tmp_path, capsys):
    run_dir, _ = run
    dataset = next((run_dir / "demos" / "demos-tile").iterdir())
    assert main(["run", "task=reach", "learner=context_translation", f"learner.demos={dataset}",
                 f"run.root={tmp_path}"]) != 0
    assert "holds demonstrations of task 'tile', not 'reach'" in capsys.readouterr().err
    assert main(["run", "task=tile", "learner=context_translation", f"learner.demos={tmp_path / 'nothing'}",
                 f"run.root={tmp_path}"]) != 0
    assert "not found" in capsys.readouterr().err
    assert not any(tmp_path.rglob("config.yaml"))


def test_resume_goes_on_from_the_last_checkpoint_on_its_own_demos_as_the_straight_run_would(run, tmp_path, capsys):
    """resume=RUN: the first run's demonstrations and split, its weights, Adam and RNGs; the translator after
    2 + 2 steps equals the one after 4 straight on the same demonstrations. A changed model is refused."""
    import torch

    from skillforge.plugins.learners.context_translation.checkpoint import load_translator

    run_dir, _ = run
    dataset = next((run_dir / "demos" / "demos-tile").iterdir())
    common = ["task=tile", "learner=context_translation", "learner.validate_every=2", "learner.train.log_every=2",
              "learner.eval_contexts=0", "learner.workers=0", "learner.progress=false", f"run.root={tmp_path}"]
    first = run_cli(*common, f"learner.demos={dataset}", "learner.train.steps=2")
    assert (first / "checkpoints" / "training_state.pt").is_file()
    resumed = run_cli(*common, "learner.train.steps=4", f"resume={first}")
    straight = run_cli(*common, f"learner.demos={dataset}", "learner.train.steps=4")
    a, _ = load_translator(resumed / "checkpoints" / "translator.pt")
    b, _ = load_translator(straight / "checkpoints" / "translator.pt")
    for name, value in b.state_dict().items():
        torch.testing.assert_close(a.state_dict()[name], value)
    assert json.loads((resumed / "summary.json").read_text())["best_step"] == \
        json.loads((straight / "summary.json").read_text())["best_step"]
    capsys.readouterr()
    assert main(["run", *common, "learner.train.steps=4", "learner.model.feature_size=50", f"resume={first}"]) != 0
    err = capsys.readouterr().err.strip()
    assert "trained with other model.feature_size" in err and "\n" not in err
