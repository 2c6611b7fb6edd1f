"""Policy files: a learner's training state plus our metadata, written atomically, read with ``weights_only``.

A file is a dict of tensors (``actor_state_dict``, and what its learner needs to resume: for ppo
rsl-rl's own ``critic_state_dict`` and ``optimizer_state_dict``, so rsl-rl's ``OnPolicyRunner.load``
reads it too) plus a ``skillforge`` entry of plain data: format, the learner that wrote it, the run's
resolved config, the actor's rsl-rl model config, the spaces, the task's view, iterations, env steps,
the learning-curve history and the provenance (versions, commit). A shipped file adds its evaluation
table. Plain data is all ``torch.load(..., weights_only=True)`` needs, so a file can never run code.

Format 1 (``skillforge-ppo``) is what learner=ppo wrote before dagger was a learner of its own; it
still loads, its learner read from its config.
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skillforge.errors import CheckpointError
from skillforge.plugins.learners.policies.loader import pretrained_path, shipped_names

FORMAT = "skillforge-policy"
FORMAT_VERSION = 2
LEGACY_FORMATS = {("skillforge-ppo", 1)}  # read, never written
LATEST = "latest.pt"


def checkpoint_name(iteration: int) -> str:
    """``model_<iterations done>.pt``: resuming from it starts iteration ``iteration`` (counting from 0)."""
    return f"model_{iteration}.pt"


def write_checkpoint(checkpoint_dir: Path, state: dict[str, Any], iteration: int, meta: dict[str, Any]) -> Path:
    """Write ``model_<iteration>.pt`` and ``latest.pt`` (same bytes), each via a temp file and a rename."""
    info = {"format": FORMAT, "format_version": FORMAT_VERSION, "iteration": iteration,
            "training_state": sorted(state), **meta}
    payload = {**state, "iter": iteration, "infos": None, "skillforge": plain(info)}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    data = buffer.getvalue()
    checkpoint_dir.mkdir(parents=True, exist_ok=True)
    path = checkpoint_dir / checkpoint_name(iteration)
    for target in (path, checkpoint_dir / LATEST):
        _write_atomic(target, data)
    return path


def write_policy_file(target: Path, payload: dict[str, Any]) -> Path:
    if target.is_dir():
        raise CheckpointError(f"{target} is a directory; give the .pt file to write")
    if target.parent.name == "checkpoints" and (target.name == LATEST or re.fullmatch(r"model_\d+\.pt", target.name)):
        raise CheckpointError(f"{target} is a run's resumable checkpoint, which a policy-only file would replace; "
                              "export to another file (e.g. policy.pt)")
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    target.parent.mkdir(parents=True, exist_ok=True)
    _write_atomic(target, buffer.getvalue())
    return target


def plain(value: Any) -> Any:
    """Numpy scalars and arrays as Python numbers and lists, tuples as lists, str subclasses (torch.__version__) as
    str: what a weights-only load accepts."""
    if isinstance(value, str):
        return str(value)
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def resolve_checkpoint(source: str | Path) -> Path:
    """A run directory means its ``checkpoints/latest.pt``, ``pretrained:NAME`` the shipped file; a file means itself."""
    if str(source).startswith("pretrained:"):
        path = pretrained_path(str(source))
        if not path.is_file():
            raise CheckpointError(f"no pretrained policy {path.stem!r}; shipped: {', '.join(shipped_names())}")
        return path
    path = Path(source)
    if path.is_dir():
        latest = path / "checkpoints" / LATEST
        if not latest.is_file():
            raise CheckpointError(f"{path} has no checkpoints/{LATEST}; pass a run directory that wrote a "
                                  "checkpoint, or a checkpoints/model_<N>.pt file")
        return latest
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} not found; pass a run directory or a checkpoints/model_<N>.pt")
    return path


def load_file(path: Path, device: str = "cpu") -> Any:
    """``torch.load`` with weights only; a missing, unreadable or code-carrying file is a one-line error."""
    try:
        return torch.load(path, map_location=device, weights_only=True)
    except FileNotFoundError as exc:
        raise CheckpointError(f"checkpoint {path} not found; pass a run directory or model_<N>.pt") from exc
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError... for broken files
        if "Weights only load failed" in str(exc):
            raise CheckpointError(f"checkpoint {path} holds objects a weights-only load refuses; it was not written "
                                  "by skillforge, pass one of <run>/checkpoints/*.pt") from exc
        reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0].split(". ")[0][:160]
        raise CheckpointError(f"checkpoint {path} is corrupt or truncated ({reason}); use another "
                              "checkpoints/model_<N>.pt of the run, or train again") from exc


def is_policy_file(payload: Any) -> bool:
    """Whether a loaded payload is one of ours (any readable format), so other plugins may claim the rest."""
    meta = payload.get("skillforge") if isinstance(payload, dict) else None
    return isinstance(meta, dict) and meta.get("format") in {FORMAT, *(f for f, _ in LEGACY_FORMATS)}


def read_checkpoint(path: Path, device: str = "cpu", for_training: bool = True, payload: Any = None) -> dict[str, Any]:
    """The checkpoint's dict with its metadata brought to the current format; anything unreadable, foreign or
    incomplete is a one-line ``CheckpointError``.

    ``for_training=False`` accepts a policy-only export (the actor without the learner's training state).
    """
    payload = load_file(path, device) if payload is None else payload
    if not is_policy_file(payload):
        raise CheckpointError(f"{path} is not a skillforge policy file; pass one of <run>/checkpoints/*.pt "
                              "written by learner=ppo or learner=dagger")
    meta = payload["skillforge"]
    version = (meta.get("format"), meta.get("format_version"))
    if version != (FORMAT, FORMAT_VERSION) and version not in LEGACY_FORMATS:
        raise CheckpointError(f"checkpoint {path} has format {version[0]} version {version[1]}, this skillforge "
                              f"reads {FORMAT} {FORMAT_VERSION}; load it with the skillforge version that wrote it")
    if version in LEGACY_FORMATS:
        payload["skillforge"] = upgrade_legacy_meta(meta)
    needed = payload["skillforge"].get("training_state", ["actor_state_dict"]) if for_training else ["actor_state_dict"]
    if for_training and payload["skillforge"].get("policy_only"):
        raise CheckpointError(f"checkpoint {path} is a policy-only export (no training state); resume from the "
                              "run's checkpoints/model_<N>.pt, or start a new run from it with learner.init=")
    missing = [key for key in needed if key not in payload]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {', '.join(missing)}; it is incomplete, use another one")
    return payload


# format 1 was written for the grasp task's flat config: its view keys, as the grouped config names them now
_LEGACY_VIEW = {"image_size": "cameras.image_size", "cameras": "cameras.count", "randomize": "cameras.randomize",
                "camera_jitter": "cameras.jitter"}


def upgrade_legacy_meta(meta: dict[str, Any]) -> dict[str, Any]:
    """Format 1's metadata in format 2's terms: its learner (dagger when every iteration was the DAgger warm
    start), its view (the grasp task's camera keys, which format 1 did not record), its training state."""
    config = meta.get("config") or {}
    learner_config = config.get("learner") or {}
    iterations = int(meta.get("iteration", 0))
    warm = int(learner_config.get("warm_start_iterations", 0) or 0)
    learner = "dagger" if warm and iterations <= warm else "ppo"
    task = config.get("task") or {}
    view = {_LEGACY_VIEW.get(key, key.replace("camera_", "cameras.", 1)): value for key, value in task.items()
            if key in _LEGACY_VIEW or key.startswith("camera_")}
    return {**meta, "learner": learner, "learner_config": learner_config, "view": view,
            "training_state": ["actor_state_dict", "critic_state_dict", "optimizer_state_dict"],
            "legacy_format": f"format {meta.get('format_version')}, {meta.get('format')}"}


def load_state_or_raise(module: torch.nn.Module, state: dict[str, Any], path: Path, what: str) -> None:
    """``module.load_state_dict`` with a mismatch reported as a one-line ``CheckpointError``."""
    try:
        module.load_state_dict(state, strict=True)
    except (RuntimeError, KeyError, ValueError) as exc:
        reason = " ".join(line.strip() for line in str(exc).strip().splitlines()[:2])[:240]
        raise CheckpointError(f"checkpoint {path} does not fit this {what} ({reason}); use the task and "
                              "learner config it was trained with (config=<run>/config.yaml)") from exc
