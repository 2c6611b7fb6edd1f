"""A keypoint image encoder for rsl-rl's ``CNNModel``: where things are, as coordinates.

Grasping from a fixed camera is mostly *where*: where the object lies relative to the gripper. A
flattened conv map makes the MLP learn that geometry from scratch; a spatial soft-argmax (Levine et
al. 2016, "End-to-End Training of Deep Visuomotor Policies") gives each feature channel's expected
image position directly, and the MLP subtracts the gripper's position from the proprio group.
docs/lab/image-encoders.md has the offline comparison with the flattened CNN that chose it.

``KeypointCNNModel`` is rsl-rl's ``CNNModel`` with this encoder in place of its ``CNN``: the MLP head,
distribution, normalization, export and state-dict layout are rsl-rl's own.
"""

from __future__ import annotations

import contextlib
import io
from typing import Any

import torch
from rsl_rl.models import CNNModel
from rsl_rl.utils import resolve_nn_activation
from torch import nn


class SpatialSoftmaxEncoder(nn.Module):
    """Conv layers, then per channel the soft-argmax (x, y) in [-1, 1] and the channel's peak activation.

    Attributes ``output_dim`` and ``output_channels`` (None: flat) are what ``CNNModel`` reads of an encoder.
    """

    def __init__(self, input_dim: tuple[int, int], input_channels: int, output_channels: list[int],
                 kernel_size: list[int], stride: list[int], activation: str = "elu") -> None:
        super().__init__()
        layers: list[nn.Module] = []
        channels, (h, w) = input_channels, tuple(int(v) for v in input_dim)
        for out, k, s in zip(output_channels, kernel_size, stride):
            layers += [nn.Conv2d(channels, out, k, s, padding=k // 2), resolve_nn_activation(activation)]
            channels, h, w = out, (h + 2 * (k // 2) - k) // s + 1, (w + 2 * (k // 2) - k) // s + 1
        self.features = nn.Sequential(*layers[:-1])  # soft-argmax reads the last conv's raw response
        self.temperature = nn.Parameter(torch.ones(1))
        ys, xs = torch.meshgrid(torch.linspace(-1.0, 1.0, h), torch.linspace(-1.0, 1.0, w), indexing="ij")
        self.register_buffer("grid", torch.stack([xs.reshape(-1), ys.reshape(-1)], dim=1), persistent=False)
        self.output_dim = 3 * channels
        self.output_channels = None

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        maps = self.features(image).flatten(2)  # (B, C, H*W)
        attention = torch.softmax(maps / self.temperature, dim=-1)
        points = attention @ self.grid  # (B, C, 2): expected x, y of each channel
        peak = maps.amax(dim=-1, keepdim=True)  # how strongly the channel sees its thing at all
        return torch.cat([points, peak], dim=-1).flatten(1)


class KeypointCNNModel(CNNModel):
    """rsl-rl's ``CNNModel`` whose image groups go through a :class:`SpatialSoftmaxEncoder` each."""

    def __init__(self, obs, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 keypoint_cfg: dict[str, Any] | None = None, cnns: nn.ModuleDict | None = None, **kwargs: Any) -> None:
        built_here = cnns is None
        if cnns is None:
            if keypoint_cfg is None:
                raise ValueError("KeypointCNNModel needs keypoint_cfg (output_channels, kernel_size, stride)")
            self._get_obs_dim(obs, obs_groups, obs_set)
            cnns = nn.ModuleDict({
                group: SpatialSoftmaxEncoder(self.obs_dims_2d[i], self.obs_channels_2d[i], **keypoint_cfg)
                for i, group in enumerate(self.obs_groups_2d)})
        quiet = contextlib.redirect_stdout(io.StringIO()) if built_here else contextlib.nullcontext()
        with quiet:  # rsl-rl announces "Sharing CNN encoders" for any encoder it did not build itself
            super().__init__(obs, obs_groups, obs_set, output_dim, cnns=cnns, **kwargs)
