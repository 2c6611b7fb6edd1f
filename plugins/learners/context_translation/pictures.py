"""What a person looks at after an evaluation: the paper's Fig. 6 as a grid, and success against the threshold."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from skillforge.plugins.learners.context_translation.evaluation import known_cell
from skillforge.tasks.tile.detector import detect_cell, detect_tile, draw_detections

COLUMNS = ("source final", "target first", "translated final", "ground truth final")
SCALE = 4  # 48 px frames drawn at 192 px


def _label(image: np.ndarray, text: str, colour: tuple[int, int, int] = (0, 0, 0)) -> np.ndarray:
    banner = np.full((18, image.shape[1], 3), 255, np.uint8)
    cv2.putText(banner, text, (3, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv2.LINE_AA)
    return np.concatenate([banner, image], axis=0)


def trial_row(source_final: np.ndarray, target_first: np.ndarray, translated_final: np.ndarray,
              truth_final: np.ndarray | None, caption: str, ok: bool,
              known: np.ndarray | None = None) -> np.ndarray:
    """One trial: the four frames, boxes drawn as the judge saw them (red tile, green cell; ``known``: the cell's
    known centre, ``learner.judge.cell=known``)."""
    cell = detect_cell(target_first) if known is None else known_cell(known)
    frames = [draw_detections(source_final, detect_tile(source_final), None, SCALE),
              draw_detections(target_first, None, cell, SCALE),
              draw_detections(translated_final, detect_tile(translated_final), cell, SCALE)]
    blank = np.full_like(frames[0], 255)
    frames.append(blank if truth_final is None else draw_detections(truth_final, detect_tile(truth_final), cell,
                                                                    SCALE))
    gap = np.full((frames[0].shape[0], 4, 3), 255, np.uint8)
    row = np.concatenate([x for f in frames for x in (f, gap)][:-1], axis=1)
    return _label(row, caption, (0, 120, 0) if ok else (200, 0, 0))


def write_grid(rows: list[np.ndarray], path: Path, title: str) -> None:
    """Rows under one header naming the columns; written as PNG."""
    if not rows:
        return
    width = rows[0].shape[1]
    header = np.full((22, width, 3), 255, np.uint8)
    cell = (width + 4) // len(COLUMNS)
    for k, name in enumerate(COLUMNS):
        cv2.putText(header, name, (k * cell + 4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    body = np.concatenate([header, *rows], axis=0)
    body = _label(body, title)
    cv2.imwrite(str(path), cv2.cvtColor(body, cv2.COLOR_RGB2BGR))


def threshold_curve(table: dict, path: Path, threshold: float, title: str) -> None:
    """Overall success of every method against the judge's threshold, the chosen threshold marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
    for method, row in table.items():
        points = sorted((float(t), rate) for t, rate in row["by_threshold"].items())
        ax.plot([p[0] for p in points], [100 * p[1] for p in points], marker="o", label=method)
    ax.axvline(threshold, color="grey", linestyle="--", linewidth=1)
    ax.set_xlabel("threshold (px at 48 x 48)")
    ax.set_ylabel("success (%)")
    ax.set_ylim(-2, 102)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
