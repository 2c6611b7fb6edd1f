"""Checkpoints: rsl-rl's training state plus our metadata, written atomically, read with ``weights_only``.

A file is rsl-rl's own dict (``actor_state_dict``, ``critic_state_dict``, ``optimizer_state_dict``,
``iter``, ``infos``), so rsl-rl's ``OnPolicyRunner.load`` reads it too, plus a ``skillforge`` entry
of plain data: format, versions, the run's resolved config, the PPO numbers, the rsl-rl model
config, the space summary, iterations, env steps and the learning-curve history. Plain data is all
``torch.load(..., weights_only=True)`` needs, so a checkpoint can never run code when loaded.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from skillforge.plugins.learners.ppo.plugin import PRETRAINED_DIR, PRETRAINED_PREFIX, pretrained_path

from skillforge.errors import CheckpointError

FORMAT = "skillforge-ppo"
FORMAT_VERSION = 1
LATEST = "latest.pt"
_STATE_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict")


def checkpoint_name(iteration: int) -> str:
    """``model_<iterations done>.pt``: resuming from it starts iteration ``iteration`` (counting from 0)."""
    return f"model_{iteration}.pt"


def write_checkpoint(checkpoint_dir: Path, state: dict[str, Any], iteration: int, meta: dict[str, Any]) -> Path:
    """Write ``model_<iteration>.pt`` and ``latest.pt`` (same bytes), each via a temp file and a rename."""
    info = {"format": FORMAT, "format_version": FORMAT_VERSION, "iteration": iteration, **meta}
    payload = {**state, "iter": iteration, "infos": None, "skillforge": plain(info)}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    data = buffer.getvalue()
    checkpoint_dir.mkdir(parents=True, exist_ok=True)
    path = checkpoint_dir / checkpoint_name(iteration)
    for target in (path, checkpoint_dir / LATEST):
        _write_atomic(target, data)
    return path


def export_policy(source: Path, target: Path) -> Path:
    """A policy-only copy of a checkpoint (actor weights and metadata): what ships as ``pretrained:NAME``."""
    payload = read_checkpoint(source)
    meta = {**payload["skillforge"], "policy_only": True, "exported_from": str(source)}
    return _write_policy_file(target, {"actor_state_dict": payload["actor_state_dict"], "skillforge": plain(meta)})


def _write_policy_file(target: Path, payload: dict[str, Any]) -> Path:
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    target.parent.mkdir(parents=True, exist_ok=True)
    _write_atomic(target, buffer.getvalue())
    return target


ENSEMBLE_RULES = ("mean", "medoid")  # how an ensemble's members act as one (policy.EnsembleActor)


def export_ensemble(sources: list[Path], target: Path, rule: str = "mean") -> Path:
    """One policy-only file holding the actors of several runs of one recipe (seeds, say): it acts with the mean
    of their actions. The members must see the same observations, from the same task view (camera keys), through
    the same network; the file's config and metadata are the first member's, and ``members`` lists each member's
    origin, iterations and config. A source that is an ensemble already adds all its members, so an ensemble
    grows by new runs without its original runs at hand. ``rule`` is how they combine (``policy.EnsembleActor``)."""
    if rule not in ENSEMBLE_RULES:
        raise CheckpointError(f"ensemble rule {rule!r} is not one of {', '.join(ENSEMBLE_RULES)}")
    payloads = [read_checkpoint(path, for_training=False) for path in sources]
    if len(sources) < 2 and "member_state_dicts" not in payloads[0]:
        return export_policy(sources[0], target)
    first = payloads[0]["skillforge"]
    for path, payload in zip(sources[1:], payloads[1:], strict=True):
        meta = payload["skillforge"]
        for key in ("spaces", "model"):
            if meta.get(key) != first.get(key):
                raise CheckpointError(f"ensemble member {path} has other {key} than {sources[0]}; members must be "
                                      "runs of one task view and one network (differing only in seed, say)")
        view, first_view = _view(meta), _view(first)
        differ = sorted(set(view.items()) ^ set(first_view.items()))
        if differ:
            key = differ[0][0]
            raise CheckpointError(f"ensemble member {path} was trained with task.{key}={view.get(key)} where "
                                  f"{sources[0]} has {first_view.get(key)}; members must see one task view (the "
                                  "file's config, which eval and the policy skill check the view against, is the "
                                  "first member's)")
    members, state_dicts = [], []
    for path, payload in zip(sources, payloads, strict=True):
        if "member_state_dicts" in payload:
            members += payload["skillforge"]["members"]
            state_dicts += payload["member_state_dicts"]
        else:
            members.append({"exported_from": str(path), "iteration": payload["skillforge"]["iteration"],
                            "config": payload["skillforge"].get("config")})
            state_dicts.append(payload["actor_state_dict"])
    meta = {**first, "policy_only": True, "exported_from": str(sources[0]), "members": members,
            "ensemble_rule": rule}
    return _write_policy_file(target, {"actor_state_dict": state_dicts[0], "member_state_dicts": state_dicts,
                                       "skillforge": plain(meta)})


def is_view_key(key: str) -> bool:
    """The grasp task's view keys, as files written before tasks declared theirs (``ImageView``) recorded them."""
    return key in ("image_size", "cameras", "randomize") or key.startswith("camera_")


def _view(meta: dict) -> dict[str, Any]:
    """The task keys of a checkpoint's run config that shape its images (``skillforge.scene.is_view_key``)."""
    task = (meta.get("config") or {}).get("task") or {}
    return {key: repr(value) for key, value in task.items() if is_view_key(key)}


def plain(value: Any) -> Any:
    """Numpy scalars and arrays as Python numbers and lists, str subclasses (torch.__version__) as str:
    what a weights-only load accepts."""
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
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def resolve_checkpoint(source: str | Path) -> Path:
    """A run directory means its ``checkpoints/latest.pt``, ``pretrained:NAME`` the shipped file; a file means itself."""
    if str(source).startswith(PRETRAINED_PREFIX):
        path = pretrained_path(str(source))
        if not path.is_file():
            shipped = ", ".join(sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt")))
            raise CheckpointError(f"no pretrained policy {path.stem!r}; shipped: {shipped}")
        return path
    path = Path(source)
    if path.is_dir():
        latest = path / "checkpoints" / LATEST
        if not latest.is_file():
            raise CheckpointError(f"{path} has no checkpoints/{LATEST}; pass a ppo run directory that wrote a "
                                  "checkpoint, or a checkpoints/model_<N>.pt file")
        return latest
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} not found; pass a ppo run directory or a checkpoints/model_<N>.pt")
    return path


def read_checkpoint(path: Path, device: str = "cpu", for_training: bool = True) -> dict[str, Any]:
    """The checkpoint's dict; any unreadable, foreign or incomplete file is a one-line ``CheckpointError``.

    ``for_training=False`` accepts a policy-only export (the actor without critic and optimizer).
    """
    try:
        payload = torch.load(path, map_location=device, weights_only=True)
    except FileNotFoundError as exc:
        raise CheckpointError(f"checkpoint {path} not found; pass a ppo run directory or model_<N>.pt") from exc
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError... for broken files
        if "Weights only load failed" in str(exc):
            raise CheckpointError(f"checkpoint {path} holds objects a weights-only load refuses; it was not written "
                                  "by learner=ppo, pass one of <run>/checkpoints/*.pt") from exc
        reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0].split(". ")[0][:160]
        raise CheckpointError(f"checkpoint {path} is corrupt or truncated ({reason}); use another "
                              "checkpoints/model_<N>.pt of the run, or train again") from exc
    meta = payload.get("skillforge") if isinstance(payload, dict) else None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a skillforge ppo checkpoint; pass one of <run>/checkpoints/*.pt "
                              "written by learner=ppo")
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {path} has format version {meta.get('format_version')}, this "
                              f"skillforge reads {FORMAT_VERSION}; load it with the skillforge version that wrote it")
    missing = [key for key in (_STATE_KEYS if for_training else ("actor_state_dict",)) if key not in payload]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {', '.join(missing)}; it is incomplete, use another one")
    return payload


def load_state_or_raise(module: torch.nn.Module, state: dict[str, Any], path: Path, what: str) -> None:
    """``module.load_state_dict`` with a mismatch reported as a one-line ``CheckpointError``."""
    try:
        module.load_state_dict(state, strict=True)
    except (RuntimeError, KeyError, ValueError) as exc:
        reason = " ".join(line.strip() for line in str(exc).strip().splitlines()[:2])[:240]
        raise CheckpointError(f"checkpoint {path} does not fit this {what} ({reason}); use the task and "
                              "learner config it was trained with (config=<run>/config.yaml)") from exc
