"""What an exact resume of a translator's training needs, beside the best weights in ``translator.pt``.

``checkpoints/training_state.pt`` holds the weights as they are now (not the best ones), Adam's moments, the pair
sampler's numpy RNG, torch's RNG, the step, the loss history, the validations so far and the best weights with
their score: a run interrupted at step k and resumed trains steps k+1.. exactly as the uninterrupted run would
have. Written atomically whenever the translator file is and when a run stops; read with ``weights_only=True``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skillforge.config import config_differences
from skillforge.errors import CheckpointError
from skillforge.plugins.learners.context_translation.checkpoint import save_translator_payload
from skillforge.plugins.learners.context_translation.learner import STATE_FILE

FORMAT = "skillforge-context-translator-training"
RESUMABLE_CHANGES = ("train.steps", "train.log_every", "train.checkpoint_every", "train.sample_size",
                     "train.device")  # what a resumed run may set otherwise: none of it changes a step's arithmetic


@dataclass
class TrainingState:
    step: int  # the last step trained
    model_state: dict[str, torch.Tensor]
    optimizer_state: dict[str, Any]
    sampler_rng: dict[str, Any]  # numpy's bit-generator state
    torch_rng: torch.Tensor
    history: list[dict[str, float]]
    validation: list[dict[str, float]]
    best: tuple[float, int, dict[str, torch.Tensor]] | None  # score, step, weights
    config: dict[str, Any]  # the translator's config (config_to_dict)
    extra: dict[str, Any]  # the learner's own (dataset, train ids)

    def save(self, path: Path) -> Path:
        payload = {"format": FORMAT, "step": self.step, "model_state": self.model_state,
                   "optimizer_state": self.optimizer_state, "sampler_rng": json.dumps(self.sampler_rng),
                   "torch_rng": self.torch_rng, "history": self.history, "validation": self.validation,
                   "best": None if self.best is None else {"score": self.best[0], "step": self.best[1],
                                                           "weights": self.best[2]},
                   "config": self.config, "extra": self.extra}
        return save_translator_payload(path, payload)


def capture(step: int, model: torch.nn.Module, optimizer: torch.optim.Optimizer, rng: np.random.Generator,
            history, validation, best, config: dict[str, Any], extra: dict[str, Any]) -> TrainingState:
    """The training as it stands after ``step`` (tensors copied, so that training on does not change it)."""
    return TrainingState(step=step, model_state={k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
                         optimizer_state=_cpu(optimizer.state_dict()), sampler_rng=rng.bit_generator.state,
                         torch_rng=torch.get_rng_state(), history=[dict(r) for r in history],
                         validation=[dict(r) for r in validation],
                         best=None if best is None else (best[0], best[1], {k: v.cpu() for k, v in best[2].items()}),
                         config=config, extra=dict(extra))


def load_state(path: str | Path) -> TrainingState:
    """The state a run left in ``path`` (its run directory, its checkpoints folder or the file itself)."""
    path = Path(path)
    for candidate in (path / "checkpoints" / STATE_FILE, path / STATE_FILE, path):
        if candidate.is_file():
            path = candidate
            break
    else:
        raise CheckpointError(f"resume={path}: no {STATE_FILE} there; a learner=context_translation run writes "
                              f"checkpoints/{STATE_FILE} from its first checkpoint on (runs before this version "
                              "cannot be resumed: train again)")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated, corrupt, foreign
        reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]
        raise CheckpointError(f"resume={path} is corrupt or truncated ({reason}); resume from another copy or "
                              "train again") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"resume={path} is not a translator's training state; pass a learner="
                              "context_translation run directory")
    best = payload["best"]
    return TrainingState(step=int(payload["step"]), model_state=payload["model_state"],
                         optimizer_state=payload["optimizer_state"], sampler_rng=json.loads(payload["sampler_rng"]),
                         torch_rng=payload["torch_rng"], history=payload["history"],
                         validation=payload["validation"],
                         best=None if best is None else (best["score"], best["step"], best["weights"]),
                         config=payload["config"], extra=payload["extra"])


def changed_keys(saved: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """Dotted keys of the translator's config that differ and that a resume may not change."""
    return list(config_differences(saved, now, ignore=RESUMABLE_CHANGES))


def _cpu(value: Any) -> Any:
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().clone()
    if isinstance(value, dict):
        return {k: _cpu(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_cpu(v) for v in value]
    return value
