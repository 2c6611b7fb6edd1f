"""The context translator's config: the networks (``model``), the loss weights (``loss``), the optimisation
(``train``), and the two presets that set them together.

``paper`` is the seed paper's text as written (separate encoders En_s and En_t, no skip connections, eqs. 5-7
weighted 1:1:1). ``default`` takes the two choices of the authors' public code (Liu et al. 2018) that the text
leaves out: one shared encoder and the decoder's skip connections to the target's first frame, which are what
lets the decoder paint the target scene. Torch-free, so that a plugin can register it without loading torch.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace
from typing import Any

from skillforge.errors import ConfigError
from skillforge.fields import setting


@dataclass(kw_only=True)
class ModelConfig:
    """The networks of Table 1; the decoder mirrors the encoder's convolutions."""

    image_size: int = setting(48, "frames are image_size x image_size RGB (the paper crops to 48); divisible by the "
                                  "product of conv_strides")
    conv_channels: list[int] = setting([32, 16, 16, 8], "output channels of each encoder conv (Table 1)")
    conv_strides: list[int] = setting([1, 2, 1, 2], "stride of each encoder conv (Table 1); the decoder's "
                                                    "deconvolutions use them in reverse")
    kernel_size: int = setting(5, "kernel of every conv and deconv; Table 1 does not give one, 5 is our choice")
    feature_size: int = setting(100, "size of the features z_s, z_t and z_trans (Table 1)")
    dropout: float = setting(0.5, "dropout of the encoder's first linear, the translator and the decoder's linear")
    leak: float = setting(0.2, "negative slope of every LeakyReLU (Table 1)")
    shared_encoder: bool = setting(True, "one encoder for source frames, the target's first frame and the "
                                         "reconstruction (authors' code); false: the text's separate En_s and En_t")
    skip_connections: bool = setting(True, "feed the target first frame's conv maps into each decoder layer at the "
                                           "matching resolution (authors' code): the path that carries the target "
                                           "scene's background, which 100 features alone blur")


@dataclass(kw_only=True)
class LossConfig:
    """Weights of eqs. 5-7. Image terms are a mean per pixel channel, the alignment a mean per feature."""

    w_trans: float = setting(1.0, "weight of the translation loss, eq. (5)")
    w_rec: float = setting(1.0, "weight of the reconstruction loss, eq. (6)")
    w_align: float = setting(1.0, "weight of the feature alignment, eq. (7), against the image terms")


@dataclass(kw_only=True)
class TrainConfig:
    """Adam on random pairs of different demonstrations (pairs.py)."""

    learning_rate: float = setting(1e-3, "Adam learning rate (the paper's 1e-4; the default preset's 1e-3)")
    batch_size: int = setting(32, "pairs per optimisation step")
    steps: int = setting(3000, "optimisation steps")
    log_every: int = setting(50, "record the losses in the history (and call on_log) every N steps")
    checkpoint_every: int = setting(500, "write the checkpoint every N steps (and at the end) when a path is given")
    sample_size: int = setting(4, "frames of each kind in the sample handed to on_log")
    device: str = setting("cpu", "torch device")


@dataclass(kw_only=True)
class ContextTranslationConfig:
    """Everything one training needs; ``preset`` names the preset it was built from."""

    preset: str = setting("default", "the preset these values came from: default | paper")
    model: ModelConfig = field(default_factory=ModelConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


# Each preset sets every key that tells the two apart, so applying one over the other gives the same config.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "paper": {
        "model": {"shared_encoder": False, "skip_connections": False},
        "loss": {"w_trans": 1.0, "w_rec": 1.0, "w_align": 1.0},
        "train": {"batch_size": 32, "learning_rate": 1e-4},  # the paper gives no batch size: 32 is ours
    },
    "default": {
        "model": {"shared_encoder": True, "skip_connections": True},
        "loss": {"w_trans": 1.0, "w_rec": 1.0, "w_align": 1.0},
        # ours: 10x the paper's rate, so that the ~4,000 steps of a 30-minute CPU budget get somewhere
        "train": {"batch_size": 32, "learning_rate": 1e-3},
    },
}


def apply_preset(config: ContextTranslationConfig, name: str) -> ContextTranslationConfig:
    """A copy of ``config`` with preset ``name``'s values laid over it."""
    if name not in PRESETS:
        raise ConfigError(f"unknown context-translation preset {name!r}; presets: {', '.join(PRESETS)}")
    sections = {key: replace(getattr(config, key), **values) for key, values in PRESETS[name].items()}
    return replace(config, preset=name, **sections)


def preset_config(name: str) -> ContextTranslationConfig:
    """The config of preset ``name``."""
    return apply_preset(ContextTranslationConfig(), name)


def config_to_dict(config: ContextTranslationConfig) -> dict[str, Any]:
    """Plain nested data (what a checkpoint stores)."""
    return asdict(config)


def config_from_dict(data: dict[str, Any]) -> ContextTranslationConfig:
    """The config ``config_to_dict`` wrote; an unknown key is a one-line ``ConfigError``."""
    return _build(ContextTranslationConfig, data, "context_translation")


def _build(cls: type, data: dict[str, Any], where: str) -> Any:
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{where} has no key {unknown[0]!r}; its keys: {', '.join(known)}")
    values = {}
    for name, value in data.items():
        default = getattr(cls(), name)
        values[name] = _build(type(default), value, f"{where}.{name}") if is_dataclass(default) else value
    return cls(**values)


def check_config(config: ContextTranslationConfig) -> None:
    """One-line errors before anything is built."""
    check_model(config.model)
    for key in ("w_trans", "w_rec", "w_align"):
        weight = getattr(config.loss, key)
        if not (math.isfinite(weight) and weight >= 0):
            raise ConfigError(f"loss.{key}={weight} must be a weight >= 0")
    train = config.train
    if not (math.isfinite(train.learning_rate) and train.learning_rate > 0):
        raise ConfigError(f"train.learning_rate={train.learning_rate} must be > 0")
    for key in ("batch_size", "steps", "log_every", "checkpoint_every", "sample_size"):
        if getattr(train, key) < 1:
            raise ConfigError(f"train.{key}={getattr(train, key)} must be at least 1")


def check_model(model: ModelConfig) -> None:
    """The networks can be built: one stride per conv, a size the strides divide, a dropout in [0, 1)."""
    if not model.conv_channels or len(model.conv_channels) != len(model.conv_strides):
        raise ConfigError(f"model.conv_channels {model.conv_channels} and model.conv_strides {model.conv_strides} "
                          "must be non-empty lists of the same length")
    if min(model.conv_channels) < 1 or min(model.conv_strides) < 1:
        raise ConfigError("model.conv_channels and model.conv_strides must all be at least 1")
    scale = math.prod(model.conv_strides)
    if model.image_size < scale or model.image_size % scale:
        raise ConfigError(f"model.image_size={model.image_size} must be a multiple of {scale} (the product of "
                          f"model.conv_strides {model.conv_strides})")
    if model.kernel_size < 1 or model.kernel_size % 2 == 0:
        raise ConfigError(f"model.kernel_size={model.kernel_size} must be odd, so that 'same' padding exists")
    if not 0.0 <= model.dropout < 1.0:
        raise ConfigError(f"model.dropout={model.dropout} must be in [0, 1)")
