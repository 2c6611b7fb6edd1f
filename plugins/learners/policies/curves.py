"""The learning curve of a run: success rate and mean episode reward against env steps, as a PNG."""

from __future__ import annotations

import math
import os
from pathlib import Path

from skillforge.errors import SkillforgeError

HISTORY_KEYS = ("iteration", "steps", "success_rate", "mean_reward", "eval_success_rate", "phase")


def new_history() -> dict[str, list]:
    """Columns of per-iteration numbers; ``None`` where an iteration finished no episode."""
    return {key: [] for key in HISTORY_KEYS}


def append(history: dict[str, list], row: dict) -> None:
    rows = len(history.get("iteration", []))
    for key in HISTORY_KEYS:
        value = row.get(key)
        history.setdefault(key, [None] * rows)  # a resumed older run lacks newer columns
        history[key].append(None if isinstance(value, float) and not math.isfinite(value) else value)


def write_learning_curve(path: Path, history: dict[str, list], title: str = "") -> Path:
    """Two panels over env steps; written via a temp file, so a reader never sees half a PNG.

    A bare ``Figure`` draws with Agg whatever pyplot backend a process chose: no window, no global state.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 5.5), constrained_layout=True)
    top, bottom = figure.subplots(2, 1, sharex=True)
    steps = history["steps"]
    _plot(top, steps, history["success_rate"], "training episodes")
    _plot(top, steps, history.get("eval_success_rate", []), "deterministic evaluation", marker="o")
    warm = [s for s, phase in zip(steps, history.get("phase", [])) if phase == "dagger"]
    if warm:
        for axis in (top, bottom):
            axis.axvspan(0, max(warm), color="tab:green", alpha=0.08, label="DAgger warm start" if axis is top else None)
    top.set_ylabel("success rate")
    top.set_ylim(-0.05, 1.05)
    if top.get_legend_handles_labels()[0]:
        top.legend(loc="upper left", fontsize=8)
    _plot(bottom, steps, history["mean_reward"], "mean episode reward")
    bottom.set_ylabel("mean episode reward")
    bottom.set_xlabel("env steps")
    for axis in (top, bottom):
        axis.grid(alpha=0.3)
    if title:
        top.set_title(title)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.png")
    try:
        figure.savefig(tmp, dpi=100)
    except Exception as exc:  # a plotting failure must not hide the run's real outcome
        raise SkillforgeError(f"cannot write the learning curve {path}: {exc}") from exc
    os.replace(tmp, path)
    return path


def _plot(axis, steps: list, values: list, label: str, marker: str | None = None) -> None:
    points = [(s, v) for s, v in zip(steps, values) if v is not None]
    if points:
        xs, ys = zip(*points)
        axis.plot(xs, ys, label=label, marker=marker, linewidth=1.2, markersize=4)
