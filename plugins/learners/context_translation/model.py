"""The networks of the seed paper's Table 1: encoder, translation function, decoder, and the whole translator.

For 48 x 48 frames: four convolutions (32, 16, 16, 8 filters, strides 1, 2, 1, 2) leave 8 x 12 x 12 maps, two
linear layers make the 100 features; the decoder starts with one linear back to 8 x 12 x 12 and mirrors the
convolutions with deconvolutions (16 stride 2, 16 stride 1, 32 stride 2, 3 stride 1). Where the table is silent:
every kernel is 5 x 5 with 'same' padding, batch norm sits between each (de)convolution and its LeakyReLU, the
linear layers that feed other layers get a LeakyReLU too (as in the authors' code), and the last deconvolution
ends in tanh so that the output lies in the input's range [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn

from skillforge.plugins.learners.context_translation.config import ModelConfig, check_model

IMAGE_CHANNELS = 3


def _bottleneck_side(config: ModelConfig) -> int:
    """Side of the last conv maps: the image divided by every stride (12 for 48 x 48 and Table 1)."""
    return config.image_size // math.prod(config.conv_strides)


class Encoder(nn.Module):
    """Frames -> features z (Table 1's encoder); also every conv layer's maps, the decoder's skip connections."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        k = config.kernel_size
        blocks, channels_in = [], IMAGE_CHANNELS
        for channels, stride in zip(config.conv_channels, config.conv_strides, strict=True):
            # no conv bias: the batch norm right after it has its own
            blocks.append(nn.Sequential(nn.Conv2d(channels_in, channels, k, stride, padding=k // 2, bias=False),
                                        nn.BatchNorm2d(channels), nn.LeakyReLU(config.leak)))
            channels_in = channels
        self.convs = nn.ModuleList(blocks)
        flat = channels_in * _bottleneck_side(config) ** 2
        self.linear = nn.Sequential(nn.Flatten(), nn.Linear(flat, config.feature_size), nn.LeakyReLU(config.leak),
                                    nn.Dropout(config.dropout), nn.Linear(config.feature_size, config.feature_size))

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """``(B, 3, H, W)`` in [-1, 1] -> z ``(B, feature_size)`` and the conv maps, first layer first."""
        maps, x = [], images
        for block in self.convs:
            x = block(x)
            maps.append(x)
        return self.linear(x), maps


class Translator(nn.Module):
    """The translation function T(z_s, z_t) = z_trans: one linear layer over [z_s, z_t] (Table 1).

    Its dropout acts on the input: on the output it would put noise into eq. (7) that no weight can remove.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.dropout = nn.Dropout(config.dropout)
        self.linear = nn.Linear(2 * config.feature_size, config.feature_size)

    def forward(self, z_source: torch.Tensor, z_context: torch.Tensor) -> torch.Tensor:
        return self.linear(self.dropout(torch.cat([z_source, z_context], dim=-1)))


class Decoder(nn.Module):
    """Features -> frames (De_t): a linear layer to the encoder's last maps, then its convolutions mirrored.

    With ``skip_connections`` each deconvolution's input also gets the target first frame's encoder maps of the
    same resolution (a U-Net-like context path, as in the authors' code): the target scene's background comes
    through these, and the 100 features only have to say what moved where.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        k, side = config.kernel_size, _bottleneck_side(config)
        self.start_shape = (config.conv_channels[-1], side, side)
        self.linear = nn.Sequential(nn.Linear(config.feature_size, math.prod(self.start_shape)),
                                    nn.LeakyReLU(config.leak), nn.Dropout(config.dropout))
        self.skip_connections = config.skip_connections
        outputs = [*reversed(config.conv_channels[:-1]), IMAGE_CHANNELS]
        skips = list(reversed(config.conv_channels)) if config.skip_connections else [0] * len(outputs)
        blocks, channels_in = [], config.conv_channels[-1]
        for i, (channels, stride) in enumerate(zip(outputs, reversed(config.conv_strides), strict=True)):
            last = i == len(outputs) - 1  # the image layer: no batch norm, no LeakyReLU, so it keeps a bias
            deconv = nn.ConvTranspose2d(channels_in + skips[i], channels, k, stride, padding=k // 2,
                                        output_padding=stride - 1, bias=last)
            blocks.append(deconv if last else nn.Sequential(deconv, nn.BatchNorm2d(channels), nn.LeakyReLU(config.leak)))
            channels_in = channels
        self.deconvs = nn.ModuleList(blocks)

    def forward(self, z: torch.Tensor, context_maps: list[torch.Tensor] | None = None) -> torch.Tensor:
        """z ``(B, feature_size)`` (and, with skip connections, the context encoder's maps) -> ``(B, 3, H, W)``."""
        if self.skip_connections and context_maps is None:
            raise ValueError("this decoder has skip connections: pass the target first frame's context_maps")
        x = self.linear(z).view(-1, *self.start_shape)
        for i, block in enumerate(self.deconvs):
            if self.skip_connections:
                x = torch.cat([x, context_maps[-1 - i]], dim=1)  # the deepest maps meet the first deconvolution
            x = block(x)
        return torch.tanh(x)


@dataclass
class TranslationOutputs:
    """What one training step compares with the target frames O^t_t."""

    translation: torch.Tensor  # De_t(T(En_s(O^s_t), En_t(O^t_0))), eq. (4)
    reconstruction: torch.Tensor  # De_t(En_s(O^t_t))
    z_trans: torch.Tensor  # T(z_s, z_t)
    z_target: torch.Tensor  # En_s(O^t_t)


class ContextTranslator(nn.Module):
    """M(O^s_t, O^t_0): the source frame at t as it would look in the target context (Fig. 2).

    The text has a source encoder En_s (source frames and the reconstruction) and a separate target-first-frame
    encoder En_t; with ``shared_encoder`` one encoder plays both.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        check_model(config)
        self.config = config
        self.encoder = Encoder(config)  # En_s
        self.context_encoder = None if config.shared_encoder else Encoder(config)  # En_t
        self.translator = Translator(config)
        self.decoder = Decoder(config)

    def encode_context(self, context: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """En_t(O^t_0): the target first frame's features and conv maps."""
        return (self.context_encoder or self.encoder)(context)

    def forward(self, source: torch.Tensor, context: torch.Tensor, target: torch.Tensor) -> TranslationOutputs:
        """The translation of ``source`` into ``context`` and the reconstruction of ``target``, each ``(B, 3, H, W)``.

        Frames that pass the same encoder go through it as one batch (one batch norm statistic, fewer calls).
        """
        batch = source.shape[0]
        if self.context_encoder is None:
            z, maps = self.encoder(torch.cat([source, target, context]))
            z_source, z_target, z_context = z.split(batch)
            context_maps = [m[2 * batch:] for m in maps]
        else:
            z_source, z_target = self.encoder(torch.cat([source, target]))[0].split(batch)
            z_context, context_maps = self.context_encoder(context)
        z_trans = self.translator(z_source, z_context)
        skip = [m.repeat(2, 1, 1, 1) for m in context_maps] if self.config.skip_connections else None
        translation, reconstruction = self.decoder(torch.cat([z_trans, z_target]), skip).split(batch)
        return TranslationOutputs(translation, reconstruction, z_trans, z_target)

    def translate(self, source: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """Eq. (4) alone: ``source`` ``(B, 3, H, W)`` into the context of ``context`` (``(B, ...)`` or one frame)."""
        z_context, context_maps = self.encode_context(context)
        batch = source.shape[0]
        if z_context.shape[0] == 1 and batch > 1:
            z_context = z_context.expand(batch, -1)
            context_maps = [m.expand(batch, -1, -1, -1) for m in context_maps]
        z_trans = self.translator(self.encoder(source)[0], z_context)
        return self.decoder(z_trans, context_maps if self.config.skip_connections else None)
