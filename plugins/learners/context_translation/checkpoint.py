"""Translator files: the weights, the config as plain data, the step and the loss history.

Written atomically (a temp file in the same folder, then ``os.replace``) so that a crash mid-write leaves the
previous file whole; read with ``weights_only=True`` so that a file can never run code. Every way a file can
be unusable is a one-line ``TranslatorFileError`` naming the file and the fix.
"""

from __future__ import annotations

import io
import os
import zlib
from pathlib import Path
from typing import Any

import torch

from skillforge.errors import CheckpointError, ConfigError
from skillforge.plugins.learners.context_translation.config import (
    ContextTranslationConfig,
    config_from_dict,
    config_to_dict,
)
from skillforge.plugins.learners.context_translation.model import ContextTranslator

FORMAT = "skillforge-context-translator"
FORMAT_VERSION = 2  # 2: the frames stored packed (``PACKED``); 1 is read too
READABLE_VERSIONS = (1, 2)
PACKED = "zlib-uint8"  # a frame tensor stored deflated: rendered 48 px frames shrink about 7x, losslessly
PACK_MIN_BYTES = 1 << 16
FIX = "train again with checkpoint_path= or use another copy"


class TranslatorFileError(CheckpointError):
    """A context-translator file that is missing, truncated, corrupt, foreign or does not fit its config."""


def save_translator(path: str | Path, model: ContextTranslator, config: ContextTranslationConfig, *, step: int,
                    history: list[dict[str, float]], extra: dict[str, Any] | None = None) -> Path:
    """Write ``path`` atomically; the folder is created if needed. ``extra``: more entries (tensors, plain data),
    e.g. the learner's run config and the frames an evaluation translates."""
    payload = {"format": FORMAT, "format_version": FORMAT_VERSION, "step": int(step),
               "config": config_to_dict(config), "history": [dict(row) for row in history],
               "model_state": {k: v.detach().cpu() for k, v in model.state_dict().items()}, **(extra or {})}
    return save_translator_payload(path, payload)


def save_translator_payload(path: str | Path, payload: dict[str, Any]) -> Path:
    """Write a whole payload (one ``read_translator_file`` returned, amended) to ``path`` atomically."""
    path = Path(path)
    if path.is_dir():
        raise TranslatorFileError(f"{path} is a directory; give the .pt file to write")
    buffer = io.BytesIO()
    torch.save({**_packed(payload), "format_version": FORMAT_VERSION}, buffer)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(buffer.getvalue())
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _packed(value: Any) -> Any:
    """``value`` with every large uint8 tensor in its dicts and lists deflated (the films' frames; weights are
    float and stay as they are)."""
    if isinstance(value, dict):
        return {key: _packed(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_packed(item) for item in value]
    if isinstance(value, torch.Tensor) and value.dtype == torch.uint8 and value.numel() >= PACK_MIN_BYTES:
        deflated = zlib.compress(value.contiguous().numpy().tobytes(), 6)
        return {"packed": PACKED, "shape": list(value.shape), "data": torch.frombuffer(bytearray(deflated), dtype=torch.uint8)}
    return value


def _unpacked(value: Any) -> Any:
    """``_packed``'s inverse: the same tensors, to the byte."""
    if isinstance(value, dict):
        if value.get("packed") == PACKED:
            raw = zlib.decompress(value["data"].numpy().tobytes())
            return torch.frombuffer(bytearray(raw), dtype=torch.uint8).reshape(value["shape"])
        return {key: _unpacked(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_unpacked(item) for item in value]
    return value


def read_translator_file(path: str | Path) -> dict[str, Any]:
    """The file's payload (``model_state``, ``config``, ``step``, ``history``), checked to be one of ours."""
    path = Path(path)
    if not path.is_file():
        raise TranslatorFileError(f"context translator {path} not found; {FIX}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError... for broken files
        if "Weights only load failed" in str(exc):
            raise TranslatorFileError(f"context translator {path} holds objects a weights-only load refuses; it "
                                      f"was not written by save_translator, {FIX}") from exc
        reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]
        raise TranslatorFileError(f"context translator {path} is corrupt or truncated ({reason}); {FIX}") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise TranslatorFileError(f"{path} is not a context-translator file; pass one written by train(..., "
                                  "checkpoint_path=...)")
    if payload.get("format_version") not in READABLE_VERSIONS:
        raise TranslatorFileError(f"context translator {path} has format version {payload.get('format_version')}, "
                                  f"this skillforge reads {', '.join(map(str, READABLE_VERSIONS))}; load it with the "
                                  "version that wrote it")
    payload = _unpacked(payload)
    missing = [key for key in ("model_state", "config", "step", "history") if key not in payload]
    if missing:
        raise TranslatorFileError(f"context translator {path} lacks {', '.join(missing)}; {FIX}")
    return payload


def load_translator(path: str | Path, device: str = "cpu") -> tuple[ContextTranslator, ContextTranslationConfig]:
    """The trained model (in eval mode, on ``device``) and the config it was trained with."""
    payload = read_translator_file(path)
    try:
        config = config_from_dict(payload["config"])
        model = ContextTranslator(config.model)
        model.load_state_dict(payload["model_state"], strict=True)
    except (ConfigError, RuntimeError, KeyError, TypeError, ValueError) as exc:
        reason = " ".join(line.strip() for line in str(exc).strip().splitlines()[:2])[:240]
        raise TranslatorFileError(f"context translator {path} does not fit its own config ({reason}); {FIX}") from exc
    return model.to(device).eval(), config
