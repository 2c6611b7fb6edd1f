"""Training pairs: a source video, a target video of another demonstration, and one time step.

A context video is one demonstration seen from one camera view, every video time-normalised to the same T
frames. A pair (i, j, t) with demo_ids[i] != demo_ids[j] gives the source frame videos[i, t], the target's first
frame videos[j, 0] and the ground truth videos[j, t]. Two views of one demonstration share an id and are never
paired, nor is a video with itself: every pair crosses scenes, as at test time, when the target's scene is one
that no source video showed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PairBatch:
    """One batch of pairs: uint8 frames ``(B, H, W, 3)`` and where each came from."""

    source: np.ndarray  # O^s_t = videos[i, t]
    context: np.ndarray  # O^t_0 = videos[j, 0]
    target: np.ndarray  # O^t_t = videos[j, t]
    source_video: np.ndarray  # i
    target_video: np.ndarray  # j
    time: np.ndarray  # t


class PairSampler:
    """Draws pairs of videos of different demonstrations uniformly: the source video, then a partner, then t."""

    def __init__(self, videos: np.ndarray, demo_ids: np.ndarray) -> None:
        check_videos(videos, demo_ids)
        self.videos = videos
        self.demo_ids = np.asarray(demo_ids)
        # partners[i, :counts[i]] are the videos of other demonstrations than video i's
        others = self.demo_ids[:, None] != self.demo_ids[None, :]
        self.counts = others.sum(axis=1)
        self.partners = np.stack([np.flatnonzero(row).tolist() + [0] * (len(row) - row.sum()) for row in others])

    def sample(self, batch_size: int, rng: np.random.Generator) -> PairBatch:
        """``batch_size`` pairs, the same ones for the same state of ``rng``."""
        n, frames = self.videos.shape[:2]
        i = rng.integers(n, size=batch_size)
        j = self.partners[i, (rng.random(batch_size) * self.counts[i]).astype(np.int64)]
        t = rng.integers(frames, size=batch_size)
        return PairBatch(source=self.videos[i, t], context=self.videos[j, 0], target=self.videos[j, t],
                         source_video=i, target_video=j, time=t)


def check_videos(videos: np.ndarray, demo_ids: np.ndarray) -> None:
    """One-line ``ValueError`` unless these are uint8 (N, T, H, W, 3) videos of at least two demonstrations."""
    if not isinstance(videos, np.ndarray) or videos.dtype != np.uint8 or videos.ndim != 5 or videos.shape[-1] != 3:
        shape = getattr(videos, "shape", None)
        raise ValueError(f"videos must be a uint8 array (N videos, T frames, H, W, 3), got {shape} "
                         f"{getattr(videos, 'dtype', type(videos).__name__)}")
    ids = np.asarray(demo_ids)
    if ids.shape != (videos.shape[0],):
        raise ValueError(f"demo_ids must give one demonstration id per video: shape ({videos.shape[0]},), "
                         f"got {ids.shape}")
    distinct = len(np.unique(ids))
    if distinct < 2:
        raise ValueError(f"context translation pairs videos of different demonstrations, but all {len(ids)} "
                         f"videos show {distinct} demonstration(s); give videos of at least 2")
