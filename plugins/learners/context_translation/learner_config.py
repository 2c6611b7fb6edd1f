"""The ``context_translation`` learner's keys: where the demonstrations come from, the translator itself
(``model``, ``loss``, ``train``, laid over by ``preset``), how the checkpoint is chosen, and the held-out
evaluation that ends every run. Torch-free, so that registering the learner loads no torch."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from skillforge.errors import ConfigError
from skillforge.fields import setting
from skillforge.plugins.learners.context_translation.config import (
    PRESETS,
    ContextTranslationConfig,
    LossConfig,
    ModelConfig,
    TrainConfig,
    check_config,
)


@dataclass(kw_only=True)
class JudgeConfig:
    """The seed paper's metric: the tile found in a translated final frame, near the target cell."""

    threshold_px: float = setting(3.0, "success when the tile's centre lies within this many pixels of the target "
                                       "cell's centre, at 48 x 48 (fixed before any result was read; "
                                       "docs/lab/tile-translation.md)")
    bootstrap: int = setting(2000, "bootstrap resamples of the contexts behind every 95 % interval")
    cell: str = setting("detected", "where the target cell is: detected in the target's first frame (the paper's "
                                    "judge), or known, its projected centre from the simulator, for scenes with "
                                    "several empty cells (task.grid.open_beyond), where the frame does not say which "
                                    "one is the target", choices=("detected", "known"))


@dataclass(kw_only=True)
class LearnerConfig:
    preset: str = setting("default", "default | paper (the seed's Table 1 as written): sets model.shared_encoder, "
                                     "model.skip_connections, loss.* and train.batch_size/learning_rate; a key you "
                                     "set yourself to another value than the default preset's wins")
    demos: str = setting("", "a dataset `skillforge demos` wrote; empty: film demos_n demonstrations into the run "
                             "directory first")
    demos_n: int = setting(75, "demonstrations to film when demos is empty (validation ones included)")
    demos_validation: int = setting(20, "of those, how many are held out of fitting to choose the checkpoint")
    demos_seed: int = setting(0, "seed of the filmed demonstrations' contexts")
    views: list[str] = setting([], "camera views to train on (empty: every view of the dataset)")
    train_demos: int = setting(0, "fit on only the first N demonstrations of the train split (0: all of them); for "
                                  "the demos-count curve")
    validate_every: int = setting(500, "steps between validations; the checkpoint kept is the best one")
    eval_contexts: int = setting(20, "held-out target contexts the run ends with (first frames, every view); 0: none")
    eval_seed: int = setting(10_000, "seed of those contexts (purpose eval: never a training context)")
    reward_demos: int = setting(16, "whole training videos the translator file carries, for the rewards that follow "
                                    "a demonstration in time (reward=lfd and its parts)")
    workers: int = setting(2, "worker processes that film demonstrations and evaluation contexts")
    torch_threads: int = setting(2, "torch CPU threads")
    progress: bool = setting(True, "progress bars on stderr")
    resume: str | None = setting(None, "continue a learner=context_translation run (its directory or its "
                                      "checkpoints/training_state.pt) from its last checkpoint, exactly, on its own "
                                      "demonstrations; train.steps may be raised (writes a new run directory)")
    judge: JudgeConfig = field(default_factory=JudgeConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


def translation_config(config: LearnerConfig) -> ContextTranslationConfig:
    """The translator's own config (what its file stores), with ``preset`` laid under the keys the user set."""
    if config.preset not in PRESETS:
        raise ConfigError(f"learner.preset={config.preset!r} is unknown; presets: {', '.join(PRESETS)}")
    sections = {}
    for name in ("model", "loss", "train"):
        section = getattr(config, name)
        default = PRESETS["default"].get(name, {})
        chosen = {key: value for key, value in PRESETS[config.preset].get(name, {}).items()
                  if getattr(section, key) == default.get(key)}  # unchanged from the default preset: take ours
        sections[name] = replace(section, **chosen)
    return ContextTranslationConfig(preset=config.preset, **sections)


def check_learner(config: LearnerConfig) -> None:
    """One-line errors before a run directory exists."""
    check_config(translation_config(config))
    if not config.demos and (config.demos_n < 3 or not 1 <= config.demos_validation < config.demos_n - 1):
        raise ConfigError(f"learner.demos_n={config.demos_n} must be at least 3 and learner.demos_validation="
                          f"{config.demos_validation} in [1, demos_n - 2]: two to fit on, one to validate")
    for key in ("validate_every", "torch_threads"):
        if getattr(config, key) < 1:
            raise ConfigError(f"learner.{key}={getattr(config, key)} must be at least 1")
    for key in ("eval_contexts", "workers", "train_demos", "reward_demos"):
        if getattr(config, key) < 0:
            raise ConfigError(f"learner.{key}={getattr(config, key)} must be >= 0")
    if config.eval_contexts == 1:
        raise ConfigError("learner.eval_contexts=1: judge on 0 (none) or at least 2 held-out contexts")
    if not config.judge.threshold_px > 0 or config.judge.bootstrap < 1:
        raise ConfigError("learner.judge.threshold_px must be > 0 and learner.judge.bootstrap >= 1")
