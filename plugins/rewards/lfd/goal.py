"""The demonstrations put into the robot's context: what the learned rewards compare each frame with.

At an episode's start every demonstration frame is translated once, in one batch, into the context of the
robot's first frame; the translations are averaged over the demonstrations at every time (the 1/n sums of eqs. 8
and 9). Demonstrations differ in pace, so each is followed only from ``from_stroke`` on and resampled to the same
number of frames before the average: frame j of the goal is every demonstration at the same share of its way.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from skillforge.disk_cache import cache_folder, read_arrays, write_arrays
from skillforge.errors import ConfigError
from skillforge.plugins.learners.context_translation.checkpoint import load_translator, read_translator_file
from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.learners.context_translation.model import ContextTranslator
from skillforge.plugins.learners.context_translation.sequences import DemoSequences, from_payload

GOAL_CACHE = 512  # goals kept per reward in memory (about 0.7 MB each with the image term)
GOAL_FORMAT = 1  # of the goals kept on disk


@dataclass(frozen=True)
class Goal:
    """The translated demonstrations of one episode, averaged over demonstrations: ``(K, F)`` and ``(K, 3, H, W)``."""

    features: torch.Tensor  # mean over demos of T(z_s, z_t) at each goal frame: eq. (8)'s target
    images: torch.Tensor | None  # mean over demos of M(O^s, O^t_0) at each goal frame, in [-1, 1]: eq. (9)'s target

    @property
    def frames(self) -> int:
        return int(self.features.shape[0])


def translator_path(source: str) -> Path:
    """The translator file ``source`` names, or a one-line error saying what a translator source looks like."""
    from skillforge.plugins.learners.context_translation.plugin import translator_file

    path = translator_file(source)
    if path is None:
        raise ConfigError(f"reward.translator={source!r} names no context translator: pass pretrained:tile-translator, "
                          "a learner=context_translation run directory or its checkpoints/translator.pt")
    return path


def window_starts(strokes: list[list[str]], from_stroke: str) -> list[int]:
    """Per demonstration, its first frame of ``from_stroke`` or a later move (moves in the order they first
    appear across the demonstrations); 0 for every one when ``from_stroke`` is empty."""
    if not from_stroke:
        return [0] * len(strokes)
    order: list[str] = []
    for demo in strokes:
        order.extend(s for s in dict.fromkeys(demo) if s not in order)
    if from_stroke not in order:
        raise ConfigError(f"reward.from_stroke={from_stroke!r} is no move of these demonstrations; they have "
                          f"{', '.join(s for s in order if s) or 'none recorded'}")
    later = set(order[order.index(from_stroke):])
    starts = []
    for demo in strokes:
        starts.append(next((k for k, s in enumerate(demo) if s in later), len(demo) - 1))
    return starts


def resample_indices(start: int, frames: int, count: int) -> np.ndarray:
    """``count`` frame indices evenly from ``start`` to the last of ``frames``."""
    return np.rint(np.linspace(start, frames - 1, count)).astype(int)


class TranslatedDemos:
    """A translator and the demonstration videos it translates, windowed and resampled; ``goal`` per episode."""

    def __init__(self, source: str, *, demos: int = 0, from_stroke: str = "", untrained: bool = False, seed: int = 0,
                 device: str = "cpu") -> None:
        path = translator_path(source)
        payload = read_translator_file(path)
        sequences = from_payload(payload)
        if sequences is None or not len(sequences):
            raise ConfigError(f"context translator {path} carries no whole demonstration videos, which the learned "
                              "rewards follow; add them with skillforge.plugins.learners.context_translation.sequences."
                              "attach_sequences(FILE, DATASET) or train it again")
        model, config = load_translator(path, device)
        if untrained:  # the same shape, weights never trained: the "generic features" baseline
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed)
                model = ContextTranslator(config.model).to(device).eval()
        self.path, self.model, self.device = path, model, device
        self.image_size = config.model.image_size
        self.sequences = _first(sequences, demos)
        frames = self.sequences.frames.shape[1]
        starts = window_starts(self.sequences.strokes, from_stroke)
        self.goal_frames = frames
        index = np.stack([resample_indices(s, frames, frames) for s in starts])  # (N, K)
        picked = np.take_along_axis(self.sequences.frames, index[:, :, None, None, None], axis=1)
        self._cache: dict[tuple[bytes, bool], Goal] = {}
        self._features: torch.nn.Module | None = None  # the encoder frozen for one frame a step (encode)
        what = f"{hashlib.sha256(path.read_bytes()).hexdigest()}|{demos}|{from_stroke}|{untrained}|{seed}|{GOAL_FORMAT}"
        self._disk = cache_folder("lfd-goals", hashlib.sha256(what.encode()).hexdigest()[:20])  # shared by workers
        with torch.no_grad():  # En_s(O^s) does not depend on the context: encoded once, not every episode
            self._z_sources = self.model.encoder(frames_to_tensor(picked.reshape(-1, *picked.shape[2:]), device))[0]

    def goal(self, first_frame: np.ndarray, images: bool = True) -> Goal:
        """Every demonstration frame in the context of ``first_frame`` (uint8 H x W x 3), averaged over demos; the
        decoded frames only with ``images`` (eq. 9 needs them, eq. 8 not, and decoding is most of the cost). The
        last ``GOAL_CACHE`` goals are kept in memory, and every goal on disk for the other env workers and later runs:
        a context seen again (a training pool's) costs nothing."""
        key = (hashlib.blake2b(np.ascontiguousarray(first_frame).tobytes(), digest_size=16).digest(), images)
        goal = self._cache.pop(key, None)
        if goal is None:
            goal = self._stored(key)
            if goal is None:
                goal = self._translate(first_frame, images)
                self._keep(key, goal)
            if len(self._cache) >= GOAL_CACHE:
                self._cache.pop(next(iter(self._cache)))
        self._cache[key] = goal  # most recent last
        return goal

    def _stored(self, key: tuple[bytes, bool]) -> Goal | None:
        """A goal translated before, by this process or another (``skillforge.disk_cache``)."""
        if self._disk is None:
            return None
        stored = read_arrays(self._entry(key))
        if stored is None or ("images" in stored) != key[1]:
            return None
        images = torch.from_numpy(stored["images"]).to(self.device) if key[1] else None
        return Goal(features=torch.from_numpy(stored["features"]).to(self.device), images=images)

    def _keep(self, key: tuple[bytes, bool], goal: Goal) -> None:
        if self._disk is not None:
            arrays = {"features": goal.features.cpu().numpy()}
            if goal.images is not None:
                arrays["images"] = goal.images.cpu().numpy()
            write_arrays(self._entry(key), arrays)

    def _entry(self, key: tuple[bytes, bool]) -> Path:
        return self._disk / f"{key[0].hex()}-{int(key[1])}.npz"

    @torch.no_grad()
    def _translate(self, first_frame: np.ndarray, images: bool) -> Goal:
        model, batch = self.model, len(self._z_sources)
        z_context, maps = model.encode_context(frames_to_tensor(first_frame[None], self.device))
        z_trans = model.translator(self._z_sources, z_context.expand(batch, -1))  # T(z_s, z_t)
        n, k = len(self.sequences), self.goal_frames
        decoded = None
        if images:
            skips = [m.expand(batch, -1, -1, -1) for m in maps] if model.config.skip_connections else None
            decoded = model.decoder(z_trans, skips)  # M(O^s, O^t_0)
            decoded = decoded.view(n, k, *decoded.shape[1:]).mean(0)
        return Goal(features=z_trans.view(n, k, -1).mean(0), images=decoded)

    @torch.no_grad()
    def encode(self, image: torch.Tensor) -> torch.Tensor:
        """En_s(O^l_t): the features ``(F,)`` of the robot's frame, as the networks take it ``(3, H, W)``."""
        return self.encode_batch(image[None])[0]

    @torch.no_grad()
    def encode_batch(self, images: torch.Tensor) -> torch.Tensor:
        """En_s of many frames at once: ``(N, 3, H, W)`` -> ``(N, F)``."""
        if self._features is None:
            self._features = frozen_features(self.model.encoder, images[:1])
        return self._features(images)


def frozen_features(encoder: torch.nn.Module, example: torch.Tensor) -> torch.nn.Module:
    """The encoder's features alone, traced and frozen for inference (its batch norms folded into the convolutions):
    each env step encodes one frame, and this takes about three quarters of the eager module's time (0.9 against
    1.2 ms a 48 x 48 frame on one thread here), the same features to float rounding. TorchScript is deprecated in
    current torch (its warning is silenced here); where tracing fails, the eager module is used."""
    features = torch.nn.Sequential(*encoder.convs, encoder.linear).eval()
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return torch.jit.freeze(torch.jit.trace(features, example))
    except Exception:  # noqa: BLE001 - any failure of the optional speed-up falls back to the same math, eager
        return features


def _first(sequences: DemoSequences, count: int) -> DemoSequences:
    if not count or count >= len(sequences):
        return sequences
    return DemoSequences(frames=sequences.frames[:count], views=sequences.views[:count], ids=sequences.ids[:count],
                         strokes=sequences.strokes[:count])
