"""Run directories and the context every component of a run shares."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from skillforge.errors import RunDirectoryError
from skillforge.hooks import NO_HOOKS, Hooks


@dataclass(kw_only=True)
class TraceConfig:
    enabled: bool = field(default=True, metadata={"help": "write trace.rrd (trace=false turns it off)"})
    every: int = field(default=1, metadata={"help": "record every N-th episode"})
    images: bool = field(default=True, metadata={"help": "record camera images"})


@dataclass(kw_only=True)
class RunContext:
    """What a run's components share: where to write, the resolved config, how to emit hooks."""

    run_dir: Path
    config: dict[str, Any]
    trace: TraceConfig
    hooks: Hooks = NO_HOOKS  # the plugins' run-time hooks; NO_HOOKS calls nothing

    @property
    def trace_path(self) -> Path:
        return self.run_dir / "trace.rrd"

    @property
    def metrics_path(self) -> Path:
        return self.run_dir / "metrics.jsonl"

    @property
    def checkpoint_dir(self) -> Path:
        return self.run_dir / "checkpoints"

    def log_metrics(self, row: dict[str, Any]) -> None:
        """Append one JSON line to ``metrics.jsonl`` (non-finite numbers become null)."""
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
        with self.metrics_path.open("a") as f:
            f.write(json.dumps(clean) + "\n")


def create_run_dir(root: Path, task: str, learner: str, now: datetime | None = None) -> Path:
    """A new ``<root>/<task>-<learner>/<timestamp>/``; an existing directory is never reused."""
    run_dir = new_stamped_dir(Path(root) / f"{task}-{learner}", "run.root", root, now)
    try:
        (run_dir / "checkpoints").mkdir()
    except OSError as exc:
        raise RunDirectoryError(f"cannot create {run_dir / 'checkpoints'}: {exc.strerror}") from exc
    return run_dir


def new_stamped_dir(parent: Path, key: str, root: Path | str, now: datetime | None = None) -> Path:
    """A new ``parent/<timestamp>/`` (``-1``, ``-2``, ... when taken): an existing directory is never reused.
    What stops it is one line naming ``key`` (the option that said ``root``): a file in the way, no permission."""
    stamp = (now or datetime.now()).strftime("%Y%m%d-%H%M%S")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        for attempt in range(1000):
            candidate = parent / (stamp if attempt == 0 else f"{stamp}-{attempt}")
            try:
                candidate.mkdir()
            except FileExistsError:
                continue
            return candidate
    except (NotADirectoryError, FileExistsError) as exc:
        raise RunDirectoryError(f"{key}={root} holds a file where a folder must be ({exc.filename}); pass a "
                                f"folder as {key}") from exc
    except PermissionError as exc:
        raise RunDirectoryError(f"{key}={root} is not writable ({exc.filename}); pass a folder you can write "
                                f"to as {key}") from exc
    except OSError as exc:
        raise RunDirectoryError(f"cannot create a directory under {key}={root}: {exc.strerror} "
                                f"({exc.filename})") from exc
    raise RunDirectoryError(f"cannot create a new directory under {parent}; clean up old ones")


def resolve_run_dir(path: str | Path) -> Path:
    """A run directory given as itself or as one of its files; errors say what is missing."""
    run_dir = Path(path)
    if run_dir.is_file():
        run_dir = run_dir.parent
    if not run_dir.is_dir():
        raise RunDirectoryError(f"run directory {run_dir} not found; pass the path skillforge run printed")
    return run_dir
