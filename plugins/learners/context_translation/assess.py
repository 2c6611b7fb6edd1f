"""A trained translator against held-out target contexts: frames in, Table 2, pictures and JSON out.

Used at the end of every ``learner=context_translation`` run, by ``skillforge eval`` on a translator, and (on
the validation demonstrations) to choose the checkpoint. The sources are the training demonstrations' first
and final frames, which a translator file carries, so that an evaluation needs nothing but the file and the task.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from skillforge.demos.dataset import DemoDataset
from skillforge.plugins.learners.context_translation.evaluation import (
    Judged,
    Sources,
    Targets,
    judge_view,
    markdown,
    summarize,
)
from skillforge.plugins.learners.context_translation.learner_config import JudgeConfig
from skillforge.plugins.learners.context_translation.model import ContextTranslator
from skillforge.plugins.learners.context_translation.pictures import threshold_curve, trial_row, write_grid
from skillforge.plugins.learners.context_translation.training import translate


def sources_of(dataset: DemoDataset, ids: list[str] | tuple[str, ...], views: list[str] | tuple[str, ...]) -> Sources:
    """Each (demonstration, view) of ``ids``: its first and final frames."""
    return sources_from_videos(*dataset.videos(list(ids), list(views)), ids)


def sources_from_videos(videos: np.ndarray, index: np.ndarray, view_of: list[str],
                        ids: list[str] | tuple[str, ...]) -> Sources:
    """``Sources`` of what ``DemoDataset.videos`` returned, without reading the frames again (copies, so that
    the full videos are not kept alive, or saved, through a view)."""
    return Sources(first=np.ascontiguousarray(videos[:, 0]), final=np.ascontiguousarray(videos[:, -1]),
                   views=view_of, ids=[ids[k] for k in index])


def targets_of(dataset: DemoDataset, ids: list[str] | tuple[str, ...], view: str, cell: str = "detected") -> Targets:
    """The contexts ``ids`` in ``view``: first frames and their own demonstrations' final frames; with
    ``cell="known"`` also the target cells' projected centres from the dataset's ground truth."""
    videos = np.stack([dataset.images(i, view) for i in ids])
    cells = None
    if cell == "known":
        cells = np.asarray([dataset.truth(i)["cell_px"][view] for i in ids], dtype=float)
    return Targets(view=view, first=videos[:, 0], final=videos[:, -1], cells=cells)


def translator_fn(model: ContextTranslator):
    """The evaluation's ``TranslateFn`` for a model: first and final frames translated in one batch."""
    def run(first: np.ndarray, final: np.ndarray, target_first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = translate(model, np.concatenate([first, final]), target_first, batch_size=256)
        return out[: len(first)], out[len(first):]
    return run


def judge_all(model: ContextTranslator | None, sources: Sources, targets: list[Targets]) -> dict[str, dict[str, Judged]]:
    fn = translator_fn(model) if model is not None else None
    return {t.view: judge_view(t, sources, fn) for t in targets}


def validation_score(model: ContextTranslator, sources: Sources, targets: list[Targets],
                     judge: JudgeConfig) -> dict[str, float]:
    """Translator success on validation contexts (the score that chooses a checkpoint), per view too."""
    judged = judge_all(model, sources, targets)
    rates = {view: float(j["translator"].success(judge.threshold_px).mean()) for view, j in judged.items()}
    return {"score": float(np.mean(list(rates.values()))), **{f"success_{v}": r for v, r in rates.items()}}


def assess(model: ContextTranslator, sources: Sources, targets: list[Targets], judge: JudgeConfig, out: Path,
           *, title: str, extra: dict[str, Any] | None = None, grid_rows: int = 6) -> dict[str, Any]:
    """Judge every method, write ``eval.json``, ``eval.md``, ``threshold.png`` and ``grid.png`` into ``out``;
    returns the result: the translator's ``success_rate``/``ci95``/``per_view`` at the top, every method under
    ``methods``."""
    out.mkdir(parents=True, exist_ok=True)
    judged = judge_all(model, sources, targets)
    table = summarize(judged, judge.threshold_px, judge.bootstrap)
    head = table["translator"]
    result = {"success_rate": head["success_rate"], "trials": head["trials"], "ci95": head["ci95"],
              "per_view": head["per_view"], "threshold_px": judge.threshold_px,
              "contexts": len(targets[0].first), "sources": len(sources.final),
              "baselines": {m: {"success_rate": r["success_rate"], "ci95": r["ci95"],
                                "per_view": {v: x["success_rate"] for v, x in r["per_view"].items()}}
                            for m, r in table.items() if m != "translator"},
              "methods": table, **(extra or {})}
    (out / "eval.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "eval.md").write_text(markdown(table, judge.threshold_px, title))
    threshold_curve(table, out / "threshold.png", judge.threshold_px, title)
    _grid(model, sources, targets, judged, judge.threshold_px, out / "grid.png", title, grid_rows)
    return result


def _grid(model: ContextTranslator, sources: Sources, targets: list[Targets], judged: dict[str, dict[str, Judged]],
          threshold: float, path: Path, title: str, per_kind: int) -> None:
    """Successes, then failures, spread over views and contexts (the same trials for the same result)."""
    rng = np.random.default_rng(0)
    rows = []
    for want in (True, False):
        picks = []
        for t in targets:
            ok = judged[t.view]["translator"].success(threshold)
            found = np.argwhere(ok == want)
            if len(found):
                picks += [(t, int(c), int(n)) for c, n in found[rng.permutation(len(found))[:per_kind]]]
        for t, c, n in [picks[k] for k in rng.permutation(len(picks))[:per_kind]]:
            translated = translator_fn(model)(sources.first[n:n + 1], sources.final[n:n + 1], t.first[c])[1][0]
            j = judged[t.view]["translator"]
            end, start = j.final_distance[c, n], j.first_distance[c, n]
            why = f"ends {end:.1f} px from the cell" + (f", started {start:.1f} px from it" if start < threshold else "")
            caption = f"{'success' if want else 'failure'}: {sources.ids[n]} ({sources.views[n]}) into context {c} " \
                      f"({t.view}): {why}"
            rows.append(trial_row(sources.final[n], t.first[c], translated, None if t.final is None else t.final[c],
                                  caption, want, None if t.cells is None else t.cells[c]))
    write_grid(rows, path, title)
