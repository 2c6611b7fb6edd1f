"""The training losses of §3.2, one function per equation, and their weighted sum.

The paper writes squared L2 norms (sums). Here every term is a mean: per pixel channel for the image terms,
per feature for the alignment, so that a weight means the same whatever the image size, feature size or batch.
(The text's sums, 1:1:1 on 48 x 48 x 3 frames and 100 features, would be w_align = 100 / 6912 ~ 0.014 here.)
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from skillforge.plugins.learners.context_translation.config import LossConfig
from skillforge.plugins.learners.context_translation.model import TranslationOutputs


def translation_loss(translation: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Eq. (5): ||De_t(T(En_s(O^s_t), En_t(O^t_0))) - O^t_t||^2, as a mean per pixel channel."""
    return F.mse_loss(translation, target)


def reconstruction_loss(reconstruction: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Eq. (6): ||De_t(En_s(O^t_t)) - O^t_t||^2, as a mean per pixel channel; it keeps En_s and De_t one code."""
    return F.mse_loss(reconstruction, target)


def alignment_loss(z_trans: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
    """Eq. (7): ||z_trans - En_s(O^t_t)||^2, as a mean per feature; it pulls both sides (as the authors' code)."""
    return F.mse_loss(z_trans, z_target)


def total_loss(outputs: TranslationOutputs, target: torch.Tensor,
               weights: LossConfig) -> tuple[torch.Tensor, dict[str, float]]:
    """w_trans * eq. (5) + w_rec * eq. (6) + w_align * eq. (7), and each part (unweighted) for the log."""
    parts = {"translation": translation_loss(outputs.translation, target),
             "reconstruction": reconstruction_loss(outputs.reconstruction, target),
             "alignment": alignment_loss(outputs.z_trans, outputs.z_target)}
    total = (weights.w_trans * parts["translation"] + weights.w_rec * parts["reconstruction"]
             + weights.w_align * parts["alignment"])
    return total, {**{name: float(value.detach()) for name, value in parts.items()}, "total": float(total.detach())}
