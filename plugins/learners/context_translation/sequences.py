"""Whole demonstration videos that a translator file carries, for rewards that follow a demonstration in time.

Eqs. (8)-(10) compare the robot's frame at step t with the demonstrations' frame t translated into the robot's
context, so a reward needs every frame of a few demonstrations, not only the first and final frames the
evaluation uses. A run writes ``reward_demos`` of its training demonstrations into ``translator.pt``, one view
each (the views alternate), with the demonstrator's move at every frame (``stroke``): a reward may follow only
the part of a demonstration that its learned skill does. ``attach_sequences`` adds them to an older file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

SEQUENCES_KEY = "sequences"


@dataclass(frozen=True)
class DemoSequences:
    frames: np.ndarray  # uint8 (N, K, H, W, 3): N demonstrations, K time-normalised frames each
    views: list[str]  # the camera of each
    ids: list[str]  # the dataset's demonstration id of each
    strokes: list[list[str]]  # the demonstrator's move at every frame ("" where the task records none)

    def __len__(self) -> int:
        return len(self.frames)


def pick_sequences(dataset: Any, ids: list[str] | tuple[str, ...], views: list[str] | tuple[str, ...],
                   count: int) -> DemoSequences:
    """The first ``count`` of ``ids``, demonstration k seen from ``views[k % len(views)]``."""
    chosen = list(ids)[:count]
    picked_views = [views[k % len(views)] for k in range(len(chosen))]
    frames = np.stack([dataset.images(i, v) for i, v in zip(chosen, picked_views, strict=True)])
    strokes = []
    for i in chosen:
        truth = dataset.truth(i)
        strokes.append([str(s) for s in truth.get("stroke", [""] * frames.shape[1])])
    return DemoSequences(frames=frames, views=picked_views, ids=chosen, strokes=strokes)


def to_payload(sequences: DemoSequences) -> dict[str, Any]:
    """What ``save_translator(..., extra={SEQUENCES_KEY: ...})`` stores: a tensor and plain lists."""
    import torch

    return {"frames": torch.from_numpy(np.ascontiguousarray(sequences.frames)), "views": list(sequences.views),
            "ids": list(sequences.ids), "strokes": [list(s) for s in sequences.strokes]}


def from_payload(payload: dict[str, Any]) -> DemoSequences | None:
    """The sequences a translator file's payload carries, or None for a file written without them."""
    entry = payload.get(SEQUENCES_KEY)
    if not entry:
        return None
    return DemoSequences(frames=entry["frames"].numpy(), views=list(entry["views"]), ids=list(entry["ids"]),
                         strokes=[list(s) for s in entry["strokes"]])


def attach_sequences(path: str | Path, dataset_path: str | Path, count: int = 16) -> Path:
    """Rewrite translator file ``path`` (atomically; the weights untouched) with ``count`` whole videos of the
    training demonstrations it recorded, read from ``dataset_path`` (the dataset it was trained on)."""
    from skillforge.demos.dataset import open_dataset
    from skillforge.plugins.learners.context_translation.checkpoint import (
        read_translator_file,
        save_translator_payload,
    )

    payload = read_translator_file(path)
    dataset = open_dataset(dataset_path)
    ids = list(dict.fromkeys(payload["sources"]["ids"])) if "sources" in payload else list(dataset.ids_of("train"))
    views = list(dict.fromkeys(payload["sources"]["views"])) if "sources" in payload else list(dataset.views)
    payload[SEQUENCES_KEY] = to_payload(pick_sequences(dataset, ids, views, count))
    return save_translator_payload(path, payload)
