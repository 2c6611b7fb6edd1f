"""What skillforge can recompute but would rather not: kept on disk as plain arrays, shared between processes.

A training run's env workers each need the same expensive, deterministic things (a pooled tile context's planned
start, a demonstration's translation into that context); computed once they are kept here, keyed by everything
they depend on, so every other worker and every later run reads them instead. Entries are ``.npz`` files read
with ``allow_pickle=False`` and written atomically (a temporary file, then a rename), so two workers writing the
same entry at once cannot leave a torn file, and an unreadable one is simply computed again.

``SKILLFORGE_CACHE_DIR`` moves the cache (default: ``$XDG_CACHE_HOME/skillforge`` or ``~/.cache/skillforge``);
``SKILLFORGE_CACHE_DIR=off`` turns it off.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np


def cache_root() -> Path | None:
    """Where the cache lives, or None when ``SKILLFORGE_CACHE_DIR=off``."""
    chosen = os.environ.get("SKILLFORGE_CACHE_DIR")
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "skillforge"


def cache_folder(kind: str, key: str) -> Path | None:
    """The folder of one kind of entry (``tile-starts``, ``lfd-goals``) under one key, or None when off."""
    root = cache_root()
    return None if root is None else root / kind / key


def read_arrays(path: Path) -> dict[str, np.ndarray] | None:
    """The arrays of an entry, or None when it is missing or unreadable (then it is computed again)."""
    try:
        with np.load(path, allow_pickle=False) as entry:
            return {k: entry[k] for k in entry.files}
    except (OSError, ValueError, KeyError, EOFError):
        return None


def write_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Keep an entry; a read-only or full disk costs the next reader a recomputation, nothing else."""
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".tmp", delete=False) as handle:
            temporary = Path(handle.name)
            np.savez(handle, **arrays)
        os.replace(temporary, path)
    except OSError:
        if temporary is not None:
            temporary.unlink(missing_ok=True)
