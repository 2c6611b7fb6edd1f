"""The demonstration dataset on disk: format ``skillforge-demos`` version 1.

A directory, readable without skillforge (numpy, OpenCV and json)::

    dataset.json        what it is: format, version, task, views, frames, image sizes, the task's config,
                        the generating seed, and per demonstration its id, seed and every file's size and sha256
    split.json          {"train": [ids], "validation": [ids]}: which demonstrations a learner may fit and
                        which it may only choose on
    README.md           this description
    demo_0000/
        frames_<view>.npy   (T, S, S, 3) uint8 RGB: the learning size (48 by default), T time-normalised frames
        video_<view>.mp4    the same T frames at a viewing size (OpenCV, mp4v), for people
        truth.json          per frame (lists of length T): time, tile pose, ..., and per view the tile's and the
                            target's pixel positions; per episode: the target, the grid, every camera
        meta.json           seed, whether the demonstrator succeeded, its random style

Every file named in dataset.json is checked on open (present, its size, its sha256); a missing, truncated or
corrupt one is refused with a ``DatasetError`` naming it. A later format bumps ``version``; this reader refuses
versions it does not know rather than guess.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from skillforge.demos.recording import Demonstration, to_json
from skillforge.errors import DatasetError

FORMAT = "skillforge-demos"
VERSION = 1
FIX = "regenerate it with `skillforge demos` (or copy it again)"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _write_json(path: Path, value: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(to_json(value), indent=1) + "\n")
    os.replace(tmp, path)


def write_demo(directory: Path, demo: Demonstration, seed: int, fps: float = 5.0) -> dict[str, Any]:
    """One demonstration's files under ``directory`` (created); returns its entry for dataset.json."""
    import cv2

    directory.mkdir(parents=True, exist_ok=False)
    for view, frames in demo.images.items():
        np.save(directory / f"frames_{view}.npy", np.ascontiguousarray(frames, dtype=np.uint8))
    for view, frames in demo.viewing.items():
        path = directory / f"video_{view}.mp4"
        height, width = frames.shape[1:3]
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
        if not writer.isOpened():
            raise DatasetError(f"OpenCV cannot write {path} (mp4v); check the opencv-python-headless install")
        for frame in frames:
            writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        writer.release()
    _write_json(directory / "truth.json", demo.truth)
    _write_json(directory / "meta.json", {"seed": seed, "success": demo.success, "frames": demo.frames,
                                          "views": list(demo.views), "style": demo.style})
    files = {p.name: {"bytes": p.stat().st_size, "sha256": _sha256(p)} for p in sorted(directory.iterdir())}
    return {"id": directory.name, "seed": seed, "success": demo.success, "views": list(demo.views),
            "image_size": int(next(iter(demo.images.values())).shape[1]), "files": files}


def write_index(root: Path, header: dict[str, Any], demos: list[dict[str, Any]], split: dict[str, list[str]]) -> None:
    """dataset.json, split.json and README.md: written last, so a dataset without them is visibly unfinished."""
    _write_json(root / "split.json", split)
    (root / "README.md").write_text(__doc__.split("\n\n", 1)[1] if __doc__ else "")
    _write_json(root / "dataset.json", {"format": FORMAT, "version": VERSION, **header,
                                        "demos": sorted(demos, key=lambda d: d["id"])})


@dataclass(frozen=True)
class DemoDataset:
    """An opened, checked dataset. Arrays load on demand."""

    root: Path
    header: dict[str, Any]
    split: dict[str, list[str]]

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(self.header["views"])

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(d["id"] for d in self.header["demos"])

    @property
    def frames(self) -> int:
        return int(self.header["frames"])

    def ids_of(self, part: str) -> tuple[str, ...]:
        if part not in self.split:
            raise DatasetError(f"{self.root / 'split.json'} has no part {part!r}; it has {', '.join(self.split)}")
        return tuple(self.split[part])

    def images(self, demo_id: str, view: str) -> np.ndarray:
        """(T, S, S, 3) uint8 frames of one demonstration in one view."""
        path = self.root / demo_id / f"frames_{view}.npy"
        try:
            frames = np.load(path, allow_pickle=False)
        except Exception as exc:  # truncated after the check, or not an .npy at all
            raise DatasetError(f"{path} does not load ({type(exc).__name__}); {FIX}") from exc
        size = self.header["image_size"]
        if frames.dtype != np.uint8 or frames.shape != (self.frames, size, size, 3):
            raise DatasetError(f"{path} holds {frames.dtype}{list(frames.shape)}, not uint8"
                               f"{[self.frames, size, size, 3]}; {FIX}")
        return frames

    def truth(self, demo_id: str) -> dict[str, Any]:
        return _read_json(self.root / demo_id / "truth.json")

    def meta(self, demo_id: str) -> dict[str, Any]:
        return _read_json(self.root / demo_id / "meta.json")

    def videos(self, ids: tuple[str, ...] | list[str] | None = None,
               views: tuple[str, ...] | list[str] | None = None) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Every (demonstration, view) as one context video: (N, T, S, S, 3) uint8, the demonstration index of each
        (N,), and its view (N,). The same demonstration seen from two views is two contexts of one demo."""
        ids = list(self.ids if ids is None else ids)
        views = list(self.views if views is None else views)
        unknown = [v for v in views if v not in self.views]
        if unknown:
            raise DatasetError(f"{self.root} has views {', '.join(self.views)}, not {', '.join(unknown)}")
        videos, demo_index, view_of = [], [], []
        for k, demo_id in enumerate(ids):
            for view in views:
                videos.append(self.images(demo_id, view))
                demo_index.append(k)
                view_of.append(view)
        return np.stack(videos), np.asarray(demo_index), view_of


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise DatasetError(f"{path} is missing; {FIX}") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(f"{path} is not valid JSON (truncated or corrupt); {FIX}") from exc


def open_dataset(path: str | Path, verify: bool = True) -> DemoDataset:
    """Open and check a dataset directory (or its dataset.json): its format and version, and each listed file's
    presence, size and (``verify``) sha256."""
    root = Path(path)
    if root.name == "dataset.json":
        root = root.parent
    if not root.is_dir():
        raise DatasetError(f"dataset {root} not found; pass the directory `skillforge demos` printed")
    header = _read_json(root / "dataset.json")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise DatasetError(f"{root / 'dataset.json'} is not a {FORMAT} dataset")
    if header.get("version") != VERSION:
        raise DatasetError(f"{root / 'dataset.json'} is format version {header.get('version')}; this skillforge reads "
                           f"version {VERSION}: regenerate it or use the skillforge that wrote it")
    for demo in header["demos"]:
        for name, expected in demo["files"].items():
            file = root / demo["id"] / name
            if not file.is_file():
                raise DatasetError(f"{file} is missing; {FIX}")
            if file.stat().st_size != expected["bytes"]:
                raise DatasetError(f"{file} has {file.stat().st_size} bytes, not {expected['bytes']} (truncated?); "
                                   f"{FIX}")
            if verify and _sha256(file) != expected["sha256"]:
                raise DatasetError(f"{file} does not match its checksum (corrupt); {FIX}")
    split = _read_json(root / "split.json")
    known = {d["id"] for d in header["demos"]}
    stray = sorted({i for part in split.values() for i in part} - known)
    if stray:
        raise DatasetError(f"{root / 'split.json'} names {', '.join(stray[:3])}, not in dataset.json; {FIX}")
    return DemoDataset(root=root, header=header, split=split)
