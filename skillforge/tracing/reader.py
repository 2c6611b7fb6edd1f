"""Read a trace back with rerun-sdk's own reader: for tests, reports and comparing runs.

Everything here goes through ``rerun.chunk.RrdReader``; entity paths come from
:mod:`skillforge.tracing.entities`. Rows are ordered by step, then by the order they were logged,
so where two rows share a step the last one is what the viewer shows.

Example:
    summary = summarize(run_dir / "trace.rrd")
    steps, rewards = read_scalars(run_dir / "trace.rrd", "metrics/reward")
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from rerun.chunk import Chunk, RrdReader
from rerun.encodings import ChannelDatatype, ColorModel

from skillforge.errors import RunDirectoryError
from skillforge.tracing import entities as ent

_ROW_ID = "rerun.controls.RowId"
_SKIPPED = {_ROW_ID, "log_time"}  # wall clock: differs between identical runs
_IMAGE_BYTES = frozenset({"Image:buffer"})  # kept as Arrow, not turned into lists of ints
_CHANNELS = {"L": 1, "RGB": 3, "BGR": 3, "RGBA": 4, "BGRA": 4}
# What a skill span holds, with the value Rerun drops (an empty string is stored as an empty batch).
_SPAN_FIELDS: dict[str, Any] = {
    "skill": "", "path": "", "outcome": "", "reason": "", "duration_steps": 0, "duration_s": 0.0,
    "start_step": 0, "end_step": 0,
}  # fmt: skip


def _chunks(path: Path | str, content: str | list[str] = "/**") -> Iterator[Chunk]:
    """Chunks under ``content`` (Rerun entity filter syntax), streamed; typed errors for missing/bad files."""
    path = Path(path)
    if not path.is_file():
        raise RunDirectoryError(f"{path}: no trace file; run with trace.enabled=true or point at the run's trace.rrd")
    try:
        with warnings.catch_warnings():  # a file without footer still streams; the footer only speeds up seeks
            warnings.filterwarnings("ignore", message="RRD file has no footer")
            reader = RrdReader(path)
        yield from reader.stream().filter(content=content)
    except (RuntimeError, ValueError, OSError) as err:
        first_line = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise RunDirectoryError(
            f"{path}: not a complete Rerun recording ({first_line}); re-run, or let the run end so the tracer closes it"
        ) from None


def _rows(batch: pa.RecordBatch, static: bool, raw: frozenset[str] = frozenset()) -> list[dict[str, Any]]:
    """Rows as dicts of Python values; columns in ``raw`` stay Arrow scalars (image bytes)."""
    columns = {
        n: (list(c) if n in raw else c.to_pylist())
        for n, c in zip(batch.schema.names, batch.columns)
        if n not in _SKIPPED
    }
    row_ids = batch.column(_ROW_ID).to_pylist()
    return [
        {"_static": static, "_row_id": row_ids[i], **{n: column[i] for n, column in columns.items()}}
        for i in range(batch.num_rows)
    ]


def _sort_key(row: dict[str, Any]) -> tuple[int, int, bytes]:
    # Static rows first, then by step; RowIds grow with logging order, so they break ties.
    return (0 if row["_static"] else 1, row.get(ent.STEP_TIMELINE) or 0, row["_row_id"])


def read_entity(path: Path | str, entity: str) -> list[dict[str, Any]]:
    """All rows of one entity as dicts: timelines (``step``, ``episode``) and component columns.

    Component cells are lists (a batch per row), e.g. ``row["Scalars:scalars"] == [0.5]``; a
    column absent from a row's chunk is absent from the row. Static rows have ``_static`` True.
    """
    return _entity_rows(path, entity)


def _entity_rows(path: Path | str, entity: str, raw: frozenset[str] = frozenset()) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for chunk in _chunks(path, "/" + ent.relative(entity)):
        rows.extend(_rows(chunk.to_record_batch(), chunk.is_static, raw))
    rows.sort(key=_sort_key)
    for row in rows:
        del row["_row_id"]
    return rows


def _column_rows(
    path: Path | str, entity: str, column: str, raw: frozenset[str] = frozenset()
) -> list[dict[str, Any]]:
    return [r for r in _entity_rows(path, entity, raw) if _present(r.get(column))]


def _present(cell: Any) -> bool:
    """A cell with a value: not missing, not null, not an empty (cleared) batch."""
    if isinstance(cell, pa.Scalar):
        return bool(cell.is_valid) and len(cell) > 0
    return bool(cell)


def read_scalars(path: Path | str, entity: str, timeline: str = ent.STEP_TIMELINE) -> tuple[np.ndarray, np.ndarray]:
    """``(times, values)`` of a scalar series, e.g. ``metrics/reward`` or ``episodes/return``."""
    rows = [r for r in _column_rows(path, entity, "Scalars:scalars") if r.get(timeline) is not None]
    times = np.array([r[timeline] for r in rows], dtype=np.int64)
    values = np.array([r["Scalars:scalars"][0] for r in rows], dtype=np.float64)
    return times, values


def body_entities(path: Path | str) -> dict[str, str]:
    """Each traced body's MuJoCo name and its entity (``robot/link7`` -> ``world/robot/link7``)."""
    names: dict[str, str] = {}
    for chunk in _chunks(path, f"/{ent.WORLD}/**"):
        batch = chunk.to_record_batch()
        column = next((n for n in batch.schema.names if n.endswith(ent.BODY_NAME)), None)
        if column is not None:
            for value in batch.column(column).to_pylist():
                if value:
                    names[value[0]] = ent.relative(str(chunk.entity_path))
    return names


def read_transforms(path: Path | str, body: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(steps, translations (n,3), quaternions (n,4) xyzw)`` of a body, by its MuJoCo name."""
    entity = body_entities(path).get(body)
    if entity is None:
        return np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 4))
    rows = [r for r in _column_rows(path, entity, "Transform3D:translation") if r.get(ent.STEP_TIMELINE) is not None]
    steps = np.array([r[ent.STEP_TIMELINE] for r in rows], dtype=np.int64)
    translations = np.array([r["Transform3D:translation"][0] for r in rows], dtype=np.float64).reshape(-1, 3)
    quats = np.array([r["Transform3D:quaternion"][0] for r in rows], dtype=np.float64).reshape(-1, 4)
    return steps, translations, quats


def read_images(path: Path | str, camera: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """``(steps, frames)`` of a camera; frames come back as HxWxC (or HxW) arrays."""
    return _read_images(path, ent.camera_image_entity(camera), ent.STEP_TIMELINE)


def read_training_images(path: Path | str, name: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """``(optimisation steps, pictures)`` a learner reported as ``name`` (a ``TrainingLog`` image)."""
    return _read_images(path, f"{ent.TRAINING}/images/{ent.part(name)}", ent.TRAIN_TIMELINE)


def _read_images(path: Path | str, entity: str, timeline: str) -> tuple[np.ndarray, list[np.ndarray]]:
    steps, frames = [], []
    for row in _column_rows(path, entity, "Image:buffer", _IMAGE_BYTES):
        fmt = row["Image:format"][0]
        channels = _CHANNELS[ColorModel(fmt["color_model"]).name]
        datatype = ChannelDatatype(fmt["channel_datatype"]).name  # "U8", "F32", ...
        dtype = np.dtype(f"{datatype[0].lower()}{int(datatype[1:]) // 8}")  # numpy's "u1", "f4", ...
        raw = row["Image:buffer"].values[0].values.to_numpy(zero_copy_only=False)  # list<list<u8>> cell
        shape = (fmt["height"], fmt["width"], channels) if channels > 1 else (fmt["height"], fmt["width"])
        steps.append(row[timeline])
        frames.append(raw.view(dtype).reshape(shape))
    return np.array(steps, dtype=np.int64), frames


def read_skill_spans(path: Path | str) -> list[dict[str, Any]]:
    """Every ended skill in step order: skill, path, outcome, reason, durations, start/end step."""
    spans = [span for chunk in _chunks(path, f"/{ent.SKILLS}/**") for span in _spans(chunk)]
    return sorted(spans, key=_span_order)


def _spans(chunk: Chunk) -> list[dict[str, Any]]:
    spans = []
    for row in _rows(chunk.to_record_batch(), chunk.is_static):
        if _first(row.get("event")) == "end":
            span = {key: _first(row.get(key), default) for key, default in _SPAN_FIELDS.items()}
            spans.append({**span, "episode": _first(row.get("episode"), row.get(ent.EPISODE_TIMELINE))})
    return spans


def _first(cell: list[Any] | None, default: Any = None) -> Any:
    """A one-value component cell's value (Rerun stores an empty string as an empty batch)."""
    return cell[0] if cell else default


def _span_order(span: dict[str, Any]) -> tuple[int, int]:
    return span["end_step"], span["start_step"]


def summarize(path: Path | str) -> dict[str, Any]:
    """What a trace holds, from one pass over everything but images.

    Returns ``episodes`` (traced episodes only, so ``every=N`` counts 1 in N), ``episode_indices``,
    ``success_rate`` and ``mean_return`` over them (0.0 when none), ``steps`` (traced env steps),
    ``bodies`` and ``cameras`` (names, sorted), ``skills`` (ended spans, as
    :func:`read_skill_spans`), ``skill_durations`` ({skill: {count, mean_s, mean_steps}}) and ``notes`` (what
    the recording says it holds: an evaluation names its sample of trials).
    """
    scalars: dict[str, dict[int, float]] = defaultdict(dict)
    bodies: set[str] = set()
    cameras: set[str] = set()
    steps: set[int] = set()
    spans: list[dict[str, Any]] = []
    notes: list[str] = []  # what the recording says it holds (an evaluation's sample of its trials)
    for chunk in _chunks(path):
        entity = ent.relative(chunk.entity_path)
        parts = ent.split(entity)
        top = parts[0] if parts else ""
        if top == ent.WORLD:
            batch = chunk.to_record_batch()
            column = next((n for n in batch.schema.names if n.endswith(ent.BODY_NAME)), None)
            if column is not None:
                bodies.update(v[0] for v in batch.column(column).to_pylist() if v)
            if "/".join(parts[:2]) == ent.CAMERAS and len(parts) == 4 and parts[3] == "image" \
                    and "Image:buffer" in batch.schema.names:
                cameras.add(ent.unescape_part(parts[2]))
        elif entity in (ent.EPISODE_RETURN, ent.EPISODE_LENGTH, ent.EPISODE_SUCCESS):
            batch = chunk.to_record_batch()
            if ent.EPISODE_TIMELINE not in batch.schema.names:
                continue
            episodes = batch.column(ent.EPISODE_TIMELINE).to_pylist()
            for episode, value in zip(episodes, batch.column("Scalars:scalars").to_pylist(), strict=True):
                if value:
                    scalars[entity][episode] = value[0]
        elif entity == ent.REWARD:
            batch = chunk.to_record_batch()
            if ent.STEP_TIMELINE in batch.schema.names:
                steps.update(batch.column(ent.STEP_TIMELINE).to_pylist())
        elif top == ent.SKILLS:
            spans.extend(_spans(chunk))
        elif entity == ent.EVENTS:
            batch = chunk.to_record_batch()
            if "TextLog:text" in batch.schema.names:
                notes += [t[0] for t in batch.column("TextLog:text").to_pylist() if t and t[0].startswith("recorded:")]
    indices = sorted(scalars[ent.EPISODE_RETURN])
    returns = [scalars[ent.EPISODE_RETURN][i] for i in indices]
    successes = [scalars[ent.EPISODE_SUCCESS].get(i, 0.0) for i in indices]
    spans.sort(key=_span_order)
    return {
        "episodes": len(indices),
        "episode_indices": indices,
        "success_rate": float(np.mean(successes)) if indices else 0.0,
        "mean_return": float(np.mean(returns)) if indices else 0.0,
        "steps": len(steps),
        "bodies": sorted(bodies),
        "cameras": sorted(cameras),
        "skills": spans,
        "skill_durations": _skill_durations(spans),
        "notes": notes,
    }


def _skill_durations(spans: list[dict[str, Any]]) -> dict[str, dict[str, int | float]]:
    by_skill: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for span in spans:
        by_skill[span["skill"]].append(span)
    return {
        skill: {
            "count": len(group),
            "mean_s": float(np.mean([s["duration_s"] for s in group])),
            "mean_steps": float(np.mean([s["duration_steps"] for s in group])),
        }
        for skill, group in sorted(by_skill.items())
    }


def format_summary(summary: dict[str, Any], run_dir: Path | str | None = None) -> str:
    """:func:`summarize`'s dict as a few lines for a terminal (``skillforge inspect``)."""
    lines = [f"trace of {run_dir}"] if run_dir is not None else []
    lines += [
        f"episodes:     {summary['episodes']} traced, {summary['steps']} steps",
        f"success rate: {summary['success_rate']:.1%}",
        f"mean return:  {summary['mean_return']:.4g}",
        f"bodies:       {', '.join(summary['bodies']) or '-'}",
        f"cameras:      {', '.join(summary['cameras']) or '-'}",
        *(f"note:         {note}" for note in summary.get("notes", [])),
    ]
    if summary["skill_durations"]:
        lines.append("skills:")
        outcomes: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        for span in summary["skills"]:
            outcomes[span["skill"]][span["outcome"]] += 1
        for skill, stats in summary["skill_durations"].items():
            counts = ", ".join(f"{n} {outcome}" for outcome, n in sorted(outcomes[skill].items()))
            lines.append(
                f"  {skill:<16} {stats['count']:>4}x  mean {stats['mean_s']:.3f} s / {stats['mean_steps']:.1f} steps"
                f"  ({counts})"
            )
        lines += ["skill tree (start step, duration, outcome, reason):", *skill_tree_lines(summary["skills"])]
    return "\n".join(lines)


def skill_tree_lines(spans: list[dict[str, Any]], limit: int = 200) -> list[str]:
    """Spans as an indented tree by path (composites before their children), in start order."""
    ordered = sorted(spans, key=lambda s: (s["start_step"], ent.nesting_depth(s["path"]), s["path"]))
    lines = []
    for span in ordered[:limit]:
        depth = ent.nesting_depth(span["path"]) - 1
        lines.append(f"  {'  ' * depth}{span['skill']:<{max(4, 18 - 2 * depth)}} @{span['start_step']:<5} "
                     f"{span['duration_steps']:>4} steps {span['duration_s']:.2f} s  {span['outcome']}"
                     f"{': ' + span['reason'] if span['reason'] else ''}")
    if len(ordered) > limit:
        lines.append(f"  ... {len(ordered) - limit} more spans (--json lists them all)")
    return lines
