"""Training the context translator on videos, and applying it: ``train`` and ``translate``.

``train`` runs Adam on pairs of different demonstrations (pairs.py) against eqs. 5-7 (losses.py), logs the
losses every few steps, and writes the checkpoint atomically as it goes. It seeds torch inside a forked RNG,
so that a run is the same for the same seed and the caller's random state is left as it was. Thread counts
are the caller's to set.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from skillforge.errors import ConfigError
from skillforge.interrupts import StopRequests
from skillforge.plugins.learners.context_translation.checkpoint import save_translator
from skillforge.plugins.learners.context_translation.config import (
    ContextTranslationConfig,
    LossConfig,
    check_config,
    config_to_dict,
)
from skillforge.plugins.learners.context_translation.images import frames_to_tensor, tensor_to_frames
from skillforge.plugins.learners.context_translation.losses import total_loss
from skillforge.plugins.learners.context_translation.model import ContextTranslator
from skillforge.plugins.learners.context_translation.pairs import PairBatch, PairSampler
from skillforge.plugins.learners.context_translation.resume import TrainingState, capture

# on_log(step, loss parts, sample): the sample's uint8 frames (k, H, W, 3) side by side for a tracer
LogCallback = Callable[[int, dict[str, float], dict[str, np.ndarray]], None]
# validate(model in eval mode) -> numbers with a "score" (higher is better): what chooses the checkpoint
ValidateFn = Callable[[ContextTranslator], dict[str, float]]


@dataclass
class TrainResult:
    """The trained model (in eval mode), its config and what the training logged."""

    model: ContextTranslator
    config: ContextTranslationConfig
    history: list[dict[str, float]]  # rows of step, translation, reconstruction, alignment, total, seconds
    seconds: float
    checkpoint_path: Path | None
    best_step: int  # the step whose weights ``model`` holds (the last one without validation)
    validation: list[dict[str, float]]  # rows of step and what validate returned
    stopped_at: int | None = None  # the step after which a Ctrl-C or SIGTERM stopped it (``stops``)


def train(videos: np.ndarray, demo_ids: np.ndarray, config: ContextTranslationConfig, *, seed: int,
          progress: bool = True, checkpoint_path: str | Path | None = None,
          on_log: LogCallback | None = None, validate: ValidateFn | None = None,
          validate_every: int = 250, checkpoint_extra: dict | None = None,
          stops: StopRequests | None = None, state_path: str | Path | None = None,
          resume: TrainingState | None = None, state_extra: dict | None = None) -> TrainResult:
    """Train a ``ContextTranslator`` on uint8 ``videos`` ``(N, T, H, W, 3)`` of demonstrations ``demo_ids``.

    With ``validate`` the model is scored every ``validate_every`` steps and at the end; the weights kept (in the
    result and in ``checkpoint_path``) are those of the best score, the earliest on a tie. Without it, the last.
    ``checkpoint_extra`` goes into every file written (``save_translator(extra=)``). With ``state_path`` the whole
    training state (resume.py) is written at every validation and checkpoint and when it stops; ``resume`` (one
    such state) goes on from its step exactly as the run that wrote it would have.

    Example:
        result = train(videos, demo_ids, preset_config("default"), seed=0, checkpoint_path="ct.pt")
        frames = translate(result.model, videos[0], videos[5, 0])
    """
    check_config(config)
    sampler = PairSampler(videos, demo_ids)
    size = config.model.image_size
    if videos.shape[2:4] != (size, size):
        raise ConfigError(f"the videos' frames are {videos.shape[3]}x{videos.shape[2]} but model.image_size={size}; "
                          "resize the frames or set model.image_size")
    settings, device = config.train, torch.device(config.train.device)
    rng = np.random.default_rng(seed)
    path = Path(checkpoint_path) if checkpoint_path is not None else None
    history: list[dict[str, float]] = []
    validation: list[dict[str, float]] = []
    best: tuple[float, int, dict[str, torch.Tensor]] | None = None  # score, step, weights
    stopped_at: int | None = None
    with torch.random.fork_rng(devices=[device.index or 0] if device.type == "cuda" else []):
        torch.manual_seed(seed)
        model = ContextTranslator(config.model).to(device).train()
        optimizer = torch.optim.Adam(model.parameters(), lr=settings.learning_rate)
        first = 1
        if resume is not None:
            model.load_state_dict(resume.model_state)
            optimizer.load_state_dict(resume.optimizer_state)
            rng.bit_generator.state = resume.sampler_rng
            torch.set_rng_state(resume.torch_rng)
            history, validation = [dict(r) for r in resume.history], [dict(r) for r in resume.validation]
            if resume.best is not None:
                best = (resume.best[0], resume.best[1], {k: v.to(device) for k, v in resume.best[2].items()})
            first = resume.step + 1
        start = time.perf_counter()

        def keep_state(step: int) -> None:
            if state_path is not None:
                capture(step, model, optimizer, rng, history, validation, best, config_to_dict(config),
                        state_extra or {}).save(Path(state_path))

        with tqdm(total=settings.steps, initial=first - 1, desc="context translation", unit="step",
                  disable=not progress) as bar:
            for step in range(first, settings.steps + 1):
                batch = sampler.sample(settings.batch_size, rng)
                source, context, target = (frames_to_tensor(x, device) for x in
                                           (batch.source, batch.context, batch.target))
                loss, parts = total_loss(model(source, context, target), target, config.loss)
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                bar.update()
                if step % settings.log_every == 0 or step in (1, settings.steps):
                    history.append({"step": step, **parts, "seconds": time.perf_counter() - start})
                    bar.set_postfix({k: f"{v:.4f}" for k, v in parts.items() if k != "total"}, refresh=False)
                    if on_log is not None:
                        on_log(step, parts, log_sample(model, batch, settings.sample_size))
                if validate is not None and (step % validate_every == 0 or step == settings.steps):
                    with evaluating(model):
                        scores = validate(model)
                    validation.append({"step": step, **scores})
                    if best is None or scores["score"] > best[0]:
                        best = (scores["score"], step, {k: v.detach().clone() for k, v in model.state_dict().items()})
                        if path is not None:
                            save_translator(path, model, config, step=step, history=history,
                                            extra={**(checkpoint_extra or {}), "validation": validation})
                    bar.set_description(f"context translation (best {best[0]:.3f} at {best[1]})", refresh=False)
                elif validate is None and path is not None and (step % settings.checkpoint_every == 0
                                                                or step == settings.steps):
                    save_translator(path, model, config, step=step, history=history, extra=checkpoint_extra)
                stopping = stops is not None and stops.requested is not None  # Ctrl-C: leave after this whole step
                if step % validate_every == 0 or step % settings.checkpoint_every == 0 or step == settings.steps \
                        or stopping:
                    keep_state(step)
                if stopping:
                    stopped_at = step
                    if best is None and path is not None:  # nothing validated yet: keep what there is
                        save_translator(path, model, config, step=step, history=history, extra=checkpoint_extra)
                    break
        best_step = settings.steps
        if best is not None:
            model.load_state_dict(best[2])
            best_step = best[1]
    if stopped_at is not None and best is None:
        best_step = stopped_at
    return TrainResult(model=model.eval(), config=config, history=history, seconds=time.perf_counter() - start,
                       checkpoint_path=path, best_step=best_step, validation=validation, stopped_at=stopped_at)


def translate(model: ContextTranslator, source_video: np.ndarray, target_first_frame: np.ndarray, *,
              batch_size: int = 64) -> np.ndarray:
    """Eq. (4) over a video: uint8 ``(T, H, W, 3)`` source frames into the scene of a uint8 ``(H, W, 3)`` target
    first frame -> uint8 ``(T, H, W, 3)``, ``batch_size`` frames at a time, in eval mode (no dropout, batch-norm
    running statistics)."""
    if source_video.ndim != 4 or target_first_frame.shape != source_video.shape[1:]:
        raise ValueError(f"translate takes a (T, H, W, 3) source video and one (H, W, 3) target first frame of the "
                         f"same size, got {source_video.shape} and {target_first_frame.shape}")
    with evaluating(model) as device:
        context = frames_to_tensor(target_first_frame[None], device)
        chunks = [tensor_to_frames(model.translate(frames_to_tensor(source_video[k:k + batch_size], device), context))
                  for k in range(0, len(source_video), batch_size)]
    return np.concatenate(chunks)


def measure_losses(model: ContextTranslator, batch: PairBatch, weights: LossConfig) -> dict[str, float]:
    """Eqs. 5-7 and their weighted sum on ``batch`` in eval mode: a fixed yardstick, unlike the training log."""
    with evaluating(model) as device:
        source, context, target = (frames_to_tensor(x, device) for x in (batch.source, batch.context, batch.target))
        return total_loss(model(source, context, target), target, weights)[1]


def log_sample(model: ContextTranslator, batch: PairBatch, count: int) -> dict[str, np.ndarray]:
    """The first ``count`` pairs of ``batch`` as uint8 frames: what went in, what came out (in eval mode), what was
    expected."""
    source, context = batch.source[:count], batch.context[:count]
    with evaluating(model) as device:
        translation = tensor_to_frames(model.translate(frames_to_tensor(source, device),
                                                       frames_to_tensor(context, device)))
    return {"source": source, "target_first_frame": context, "translation": translation,
            "ground_truth": batch.target[:count]}


@contextmanager
def evaluating(model: ContextTranslator) -> Iterator[torch.device]:
    """The model in eval mode without gradients, back in its own mode afterwards; yields its device."""
    was_training = model.training
    model.eval()
    try:
        with torch.no_grad():
            yield next(model.parameters()).device
    finally:
        model.train(was_training)
