"""DAgger (Ross et al. 2011): the actor imitates the task's scripted expert on the states it visits itself.

Each iteration rolls out ``rollout_steps`` env steps. Per env and step the expert's action is executed
with probability beta (falling linearly from ``learner.beta`` to 0 over the iterations), the actor's
mean action otherwise; every visited observation is stored with the expert's action for it (DAgger's
aggregated data set), and the actor's mean is then regressed onto those labels (mean squared error)
for ``learner.updates`` minibatches drawn from the whole set. Each minibatch's images may be shifted by a
few random pixels (``learner.shift``, DrQ's augmentation): without it the actor memorizes which turn
goes with which object and does not learn the turn.

The expert (``expert_action()`` of the task) may read the simulator's state; the actor sees only its
own observation groups, so what it learns is a policy from pixels. Why not rsl-rl's
``Distillation``: its batches are single time steps of the env batch (2 samples with two worker
envs), each rollout is dropped after its update (no aggregated set), and its teacher is a network,
where ours is a scripted expert run in the workers.
"""

from __future__ import annotations

import collections
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.lib.stride_tricks import sliding_window_view
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict

from skillforge.errors import ConfigError
from skillforge.plugins.learners.policies.observations import ObservationLayout


def random_shift(images: np.ndarray, pixels: int, rng: np.random.Generator) -> np.ndarray:
    """Each HxWxC image moved by up to ``pixels`` in x and y, the border repeated into the gap."""
    return shift_images(images, pixels, *shift_offsets(len(images), pixels, rng))


def shift_offsets(count: int, pixels: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Per image, the window (row, column) of a shift by up to ``pixels``: drawn once per sample, so all of a
    sample's images (the current and the first frame) move together and keep their relative positions."""
    if pixels <= 0:
        return np.zeros(count, int), np.zeros(count, int)
    return rng.integers(0, 2 * pixels + 1, count), rng.integers(0, 2 * pixels + 1, count)


def shift_images(images: np.ndarray, pixels: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The images moved by the windows ``rows``, ``cols`` of :func:`shift_offsets`."""
    if pixels <= 0:
        return images
    count, height, width = images.shape[:3]
    padded = np.pad(images, ((0, 0), (pixels, pixels), (pixels, pixels), (0, 0)), mode="edge")
    windows = sliding_window_view(padded, (height, width), axis=(1, 2))  # a view: (N, 2p+1, 2p+1, C, H, W)
    return np.ascontiguousarray(windows[np.arange(count), rows, cols].transpose(0, 2, 3, 1))


class DemonstrationSet:
    """The aggregated (observation, expert action) pairs; images stay uint8 (7 kB a 48x48x3 sample)."""

    def __init__(self, layout: ObservationLayout, num_actions: int, capacity: int, image_shift: int = 0,
                 shift_groups: list[str] | None = None) -> None:
        if image_shift < 0:
            raise ConfigError(f"learner.shift={image_shift} must be a number of pixels >= 0")
        images = [g.name for g in layout.groups if g.image]
        unknown = sorted(set(shift_groups or ()) - set(images))
        if unknown:
            raise ConfigError(f"learner.shift_groups names {', '.join(unknown)}; the image groups are "
                              f"{', '.join(images) or 'none'}")
        self.layout, self.capacity, self.image_shift = layout, capacity, image_shift
        self._images = set(images if shift_groups is None else shift_groups)  # the groups a shift moves
        self.labels = np.zeros((capacity, num_actions), np.float32)
        self.weights = np.ones(capacity, np.float32)  # per sample, in the loss
        self.columns: dict[str, np.ndarray] = {}
        self.size = 0
        self._next = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs: dict[str, np.ndarray], labels: np.ndarray) -> np.ndarray:
        """A batch (leading env dimension) of observations and their labels; the oldest go when full.

        Returns the rows written, so that their weights can be set once the step's outcome is known.
        """
        count = len(labels)
        rows = (self._next + np.arange(count)) % self.capacity
        for group in self.layout.groups:
            batch = np.asarray(obs[group.name])
            if group.name not in self.columns:
                self.columns[group.name] = np.zeros((self.capacity, *batch.shape[1:]), batch.dtype)
            self.columns[group.name][rows] = batch
        self.labels[rows] = labels
        self.weights[rows] = 1.0
        self._next = int((self._next + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)
        return rows

    def save(self, path: Path, iteration: int) -> None:
        """The samples so far to ``path`` (an uncompressed ``.npz``, via a temp file and a rename, so that a
        stop mid-write leaves the last complete one), tagged with the iteration they were collected up to."""
        arrays = {f"column_{name}": column[:self.size] for name, column in self.columns.items()}
        arrays.update(labels=self.labels[:self.size], weights=self.weights[:self.size],
                      counters=np.array([self.size, self._next, iteration], np.int64))
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        try:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)

    def load(self, path: Path, iteration: int) -> bool:
        """The samples ``save`` wrote, if they are those of ``iteration`` and fit this set; False otherwise."""
        try:
            with np.load(path, allow_pickle=False) as saved:
                size, next_row, saved_iteration = (int(v) for v in saved["counters"])
                if saved_iteration != iteration or size > self.capacity:
                    return False
                columns = {key.removeprefix("column_"): saved[key] for key in saved.files if key.startswith("column_")}
                if set(columns) != {g.name for g in self.layout.groups}:
                    return False
                for name, column in columns.items():
                    self.columns[name] = np.zeros((self.capacity, *column.shape[1:]), column.dtype)
                    self.columns[name][:size] = column
                self.labels[:size], self.weights[:size] = saved["labels"], saved["weights"]
        except (OSError, KeyError, ValueError):
            return False
        self.size, self._next = size, next_row % self.capacity
        return True

    def sample(self, batch: int, rng: np.random.Generator,
               device: str) -> tuple[TensorDict, torch.Tensor, torch.Tensor]:
        """A minibatch: observations (images shifted if asked), labels and the samples' loss weights."""
        rows = rng.integers(0, self.size, size=min(batch, self.size))
        obs = {name: column[rows] for name, column in self.columns.items()}
        offsets = shift_offsets(len(rows), self.image_shift, rng)
        for name in self._images & obs.keys():  # one offset for all: the order does not matter
            obs[name] = shift_images(obs[name], self.image_shift, *offsets)
        obs = self.layout.to_tensordict(obs, device)
        return obs, torch.from_numpy(self.labels[rows]).to(device), torch.from_numpy(self.weights[rows]).to(device)


class Dagger:
    """Collects with the expert/actor mixture and fits the actor's mean to the expert's labels."""

    def __init__(self, actor: torch.nn.Module, envs, layout: ObservationLayout, *, iterations: int,
                 steps_per_env: int, updates: int, batch_size: int, learning_rate: float, beta: float,
                 seed: int, device: str, image_shift: int = 0, shift_groups: list[str] | None = None,
                 final_learning_rate: float | None = None, last_weight: float = 1.0, last_steps: int = 1) -> None:
        if not 0.0 <= beta <= 1.0:
            raise ConfigError(f"learner.beta={beta} must be in [0, 1]")
        for key, rate in (("learning_rate", learning_rate), ("learning_rate_final", final_learning_rate)):
            if rate is not None and not (math.isfinite(rate) and rate > 0):
                raise ConfigError(f"learner.{key}={rate} must be a learning rate > 0")
        if not (math.isfinite(last_weight) and last_weight > 0):
            raise ConfigError(f"learner.last_weight={last_weight} must be a weight > 0")
        if last_steps < 1:
            raise ConfigError(f"learner.last_steps={last_steps} must be at least 1 (the action that ends it)")
        if envs.expert_actions is None:
            raise ConfigError("the envs give no expert labels; build them with expert_labels=True")
        self.actor, self.envs, self.layout = actor, envs, layout
        self.iterations, self.steps_per_env, self.updates = iterations, steps_per_env, updates
        self.batch_size, self.beta0, self.device = batch_size, beta, device
        self.learning_rate0, self.last_weight = learning_rate, last_weight
        # per env, the rows of its episode's latest steps: an episode may span two rollouts
        self._recent_rows: list[collections.deque[int]] = [collections.deque(maxlen=last_steps)
                                                           for _ in range(envs.num_envs)]
        self.final_learning_rate = learning_rate if final_learning_rate is None else final_learning_rate
        self.data = DemonstrationSet(layout, envs.num_actions, iterations * steps_per_env * envs.num_envs,
                                     image_shift, shift_groups)
        self.optimizer = torch.optim.Adam([p for p in actor.parameters() if p.requires_grad], lr=learning_rate)
        self.rng = np.random.default_rng(seed)

    def state(self) -> dict[str, Any]:
        """What an exact resume needs besides the data set and the weights: the sampling RNG and the episodes'
        latest rows. Plain data."""
        return {"rng": self.rng.bit_generator.state, "recent_rows": [list(d) for d in self._recent_rows]}

    def restore(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
        for deque, rows in zip(self._recent_rows, state["recent_rows"], strict=True):
            deque.clear()
            deque.extend(int(r) for r in rows)

    def beta(self, iteration: int) -> float:
        """The expert's share of executed actions: ``beta`` at the first iteration, 0 after the last."""
        return self.beta0 * max(0.0, 1.0 - iteration / max(self.iterations - 1, 1))

    def learning_rate(self, iteration: int) -> float:
        """The imitation's rate at ``iteration``: a cosine from the first rate to the final one at the last.

        The usual way to let a regression settle at its end (on the grasp recipe it did not lower the loss:
        docs/lab/dagger-runs.md, run 37). The rate follows from the iteration alone, so a resumed run keeps the
        schedule.
        """
        progress = min(1.0, iteration / max(self.iterations - 1, 1))
        first, final = self.learning_rate0, self.final_learning_rate
        return final + (first - final) * 0.5 * (1.0 + math.cos(math.pi * progress))

    def collect(self, iteration: int) -> float:
        """One rollout of ``steps_per_env`` steps into the data set; returns the expert's share used."""
        beta = self.beta(iteration)
        envs, actor = self.envs, self.actor
        for _ in range(self.steps_per_env):
            obs, labels = envs.get_observations(), envs.expert_actions
            rows = self.data.add(envs.numpy_obs, labels)
            with torch.no_grad():  # not inference_mode: the normalizer's buffers are used in backward later
                actor.update_normalization(obs)
                own = actor(obs).to("cpu", torch.float32).numpy()
            take_expert = self.rng.random(len(labels)) < beta
            _, _, dones, _ = envs.step(torch.from_numpy(np.where(take_expert[:, None], labels, own).astype(np.float32)))
            self._weigh_episode_ends(rows, dones.cpu().numpy().astype(bool))
        return beta

    def _weigh_episode_ends(self, rows: np.ndarray, dones: np.ndarray) -> None:
        """Gives the last ``last_steps`` actions of each episode that just ended ``last_weight``."""
        for env, (row, done) in enumerate(zip(rows, dones, strict=True)):
            recent = self._recent_rows[env]
            recent.append(int(row))
            if done:
                self.data.weights[list(recent)] = self.last_weight
                recent.clear()

    def fit(self, iteration: int) -> float:
        """``updates`` minibatches of regression of the actor's mean onto the labels; the mean loss."""
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate(iteration)
        return fit_actor(self.actor, self.optimizer, self.data, self.updates, self.batch_size, self.rng, self.device)


def fit_actor(actor: torch.nn.Module, optimizer: torch.optim.Optimizer, data: DemonstrationSet, updates: int,
              batch_size: int, rng: np.random.Generator, device: str) -> float:
    """``updates`` minibatches from ``data`` regressing the actor's mean onto the labels; the mean loss."""
    losses = []
    for _ in range(updates):
        batch, target, weight = data.sample(batch_size, rng, device)
        per_sample = torch.nn.functional.mse_loss(actor(batch), target, reduction="none").mean(dim=-1)
        loss = (weight * per_sample).sum() / weight.sum()  # the plain mean when every weight is 1
        optimizer.zero_grad()
        loss.backward()
        if torch.distributed.is_initialized():  # under torchrun: average over ranks, as rsl-rl's PPO does
            reduce_gradients_in_buckets(actor.parameters(), torch.distributed.get_world_size(), 25.0)
        torch.nn.utils.clip_grad_norm_(actor.parameters(), 1.0)
        optimizer.step()
        losses.append(loss.item())
    return float(np.mean(losses)) if losses else float("nan")
