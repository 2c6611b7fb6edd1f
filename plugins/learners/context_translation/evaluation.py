"""The seed paper's metric (§4, Table 2), made harder to fool: every source demonstration translated into every
held-out target context, judged on the translated final frame, with two baselines that must lose.

A trial is (source video, target context, target view). It succeeds when, in the translated final frame, the tile
is found within ``threshold_px`` of the target cell (found in the target's first frame, as the paper does), and
the translated first frame shows the tile away from that cell: a translator that paints the tile in the cell at
every time step has not translated a demonstration, and neither has the target's own first frame.

The same judge scores three other ways of producing the two frames on the same trials:
``source_untranslated`` (the source's own first and final frames, in the source's context), ``target_first_frame``
(the target's first frame for both) and ``ground_truth`` (the target context's own demonstration: what a perfect
translator would draw, i.e. the judge's ceiling). The 95 % intervals resample the target contexts (the held-out
unit), not the trials, which share contexts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from skillforge.tasks.tile.detector import Detection, detect_cell, detect_tile

METHODS = ("translator", "source_untranslated", "target_first_frame", "ground_truth")
THRESHOLDS_PX = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)  # the threshold curve's points


@dataclass(frozen=True)
class Targets:
    """Held-out target contexts in one view: first frames (C, S, S, 3), and their own demonstrations' final frames
    (the ground-truth method; None when there are none). ``cells`` (C, 2): each target cell's projected centre as
    the simulator knows it, which the judge then takes as the cell (``learner.judge.cell=known``); None: the cell
    is detected in the first frame, as the paper's judge does."""

    view: str
    first: np.ndarray
    final: np.ndarray | None = None
    cells: np.ndarray | None = None


@dataclass(frozen=True)
class Sources:
    """The demonstrations that are translated: first and final frames (N, S, S, 3), with their views and ids."""

    first: np.ndarray
    final: np.ndarray
    views: Sequence[str]
    ids: Sequence[str]


# (sources' first frames, sources' final frames, one target first frame) -> translated (first, final), each (N,...)
TranslateFn = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Judged:
    """One method on one view: per (context, source) the tile-to-cell distance in the final frame and the first
    frame's (inf where something is not found)."""

    final_distance: np.ndarray  # (C, N)
    first_distance: np.ndarray  # (C, N)
    cell_found: np.ndarray  # (C,)

    def success(self, threshold: float) -> np.ndarray:
        """(C, N) bool: the tile ends within the threshold of the cell, having started outside it."""
        return (self.final_distance < threshold) & (self.first_distance >= threshold)


def _distance(tile: Detection | None, cell: Detection | None) -> float:
    return float("inf") if tile is None or cell is None else tile.distance_to(cell)


def known_cell(center: np.ndarray) -> Detection:
    """The target cell at its known projected centre (column, row), as a one-pixel detection."""
    col, row = float(center[0]), float(center[1])
    return Detection(center=(col, row), box=(int(col), int(row), int(col) + 1, int(row) + 1), area=1.0)


def _judge_pairs(first: np.ndarray, final: np.ndarray, cell: Detection | None) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([_distance(detect_tile(im), cell) for im in final]),
            np.array([_distance(detect_tile(im), cell) for im in first]))


def judge_view(targets: Targets, sources: Sources, translate: TranslateFn | None) -> dict[str, Judged]:
    """Every method that applies (``translate`` None: the baselines only) on every (context, source) of a view."""
    contexts, n = len(targets.first), len(sources.final)
    rows: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {m: [] for m in METHODS}
    cells = []
    for c in range(contexts):
        cell = detect_cell(targets.first[c]) if targets.cells is None else known_cell(targets.cells[c])
        cells.append(cell is not None)
        if translate is not None:
            rows["translator"].append(_judge_pairs(*translate(sources.first, sources.final, targets.first[c]), cell))
        rows["source_untranslated"].append(_judge_pairs(sources.first, sources.final, cell))
        same = np.repeat(targets.first[c][None], n, axis=0)
        rows["target_first_frame"].append(_judge_pairs(same, same, cell))
        if targets.final is not None:
            rows["ground_truth"].append(_judge_pairs(same, np.repeat(targets.final[c][None], n, axis=0), cell))
    return {m: Judged(final_distance=np.stack([r[0] for r in got]), first_distance=np.stack([r[1] for r in got]),
                      cell_found=np.asarray(cells)) for m, got in rows.items() if got}


def bootstrap_interval(per_context: np.ndarray, resamples: int, seed: int = 0) -> tuple[float, float]:
    """95 % percentile interval of the mean success over contexts resampled with replacement; ``per_context`` is
    (C, N) bool, one row per context."""
    rate = per_context.mean(axis=1)
    picks = np.random.default_rng(seed).integers(len(rate), size=(resamples, len(rate)))
    means = rate[picks].mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def summarize(judged: dict[str, dict[str, Judged]], threshold: float, resamples: int) -> dict:
    """Table 2: per view and overall, for every method; plus the threshold curve (overall success per method)."""
    table: dict[str, dict] = {}
    for method in METHODS:
        views = {v: j[method] for v, j in judged.items() if method in j}
        if not views:
            continue
        per_view = {}
        for view, j in views.items():
            ok = j.success(threshold)
            per_view[view] = {"success_rate": float(ok.mean()), "successes": int(ok.sum()), "trials": int(ok.size),
                              "contexts": int(ok.shape[0]), "ci95": list(bootstrap_interval(ok, resamples)),
                              "cells_found": int(j.cell_found.sum())}
        # a context in every view is one unit of the overall interval: its views' trials side by side
        overall = np.concatenate([j.success(threshold) for j in views.values()], axis=1)
        table[method] = {"success_rate": float(overall.mean()), "successes": int(overall.sum()),
                         "trials": int(overall.size), "ci95": list(bootstrap_interval(overall, resamples)),
                         "per_view": per_view,
                         "by_threshold": {str(t): float(np.concatenate([j.success(t) for j in views.values()],
                                                                       axis=1).mean()) for t in THRESHOLDS_PX}}
    return table


def markdown(table: dict, threshold: float, title: str) -> str:
    """The seed's Table 2, one row per view and method."""
    lines = [f"# {title}", "", (f"Success: the tile ends within {threshold:g} px of the target cell (48 x 48), "
                                "having started outside it. 95 % intervals resample the held-out target contexts."), "",
             "| method | view | success | failure | success rate | 95 % interval |", "|---|---|---|---|---|---|"]
    for method, row in table.items():
        for view, r in row["per_view"].items():
            lines.append(f"| {method} | {view} | {r['successes']} | {r['trials'] - r['successes']} | "
                         f"{r['success_rate']:.1%} | {r['ci95'][0]:.1%} - {r['ci95'][1]:.1%} |")
        lines.append(f"| {method} | **overall** | {row['successes']} | {row['trials'] - row['successes']} | "
                     f"**{row['success_rate']:.1%}** | {row['ci95'][0]:.1%} - {row['ci95'][1]:.1%} |")
    return "\n".join(lines) + "\n"
