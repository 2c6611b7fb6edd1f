"""``skillforge demos``: a dataset of demonstrations, one per sampled context, made in worker processes.

Each demonstration's context is ``env.reset(seed=s)`` with ``s`` from :func:`context_seeds` (the dataset's
``seed``, purpose ``demos``); evaluation draws its contexts from another purpose, so no seed of one is ever a
seed of the other by construction, and the dataset records its seeds so that anyone can check.
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from skillforge.capabilities import Demonstrates
from skillforge.demos.dataset import write_demo, write_index
from skillforge.env_factory import EnvFactory
from skillforge.errors import ConfigError, DatasetError
from skillforge.fields import setting
from skillforge.runs import new_stamped_dir

PURPOSES = {"demos": 0x5EED_DE40, "eval": 0xE7A1_0C7E}  # seed streams that never meet
RETRIES = 3  # styles a demonstrator may try in one context before the context counts as failed


@dataclass(kw_only=True)
class DemosConfig:
    n: int = setting(75, "demonstrations, one per sampled context")
    views: tuple[str, ...] = setting((), "camera views to film (default: the task's views)")
    frames: int = setting(25, "frames per demonstration after time normalisation")
    viewing_size: int = setting(240, "size (px) of the MP4s for people; 0: no MP4s")
    validation: int = setting(20, "demonstrations held out of fitting, for choosing (a recipe, a checkpoint)")
    seed: int = setting(0, "seed of the contexts (and of the split)")
    purpose: str = setting("demos", "the seed stream: demos (training data) | eval (held-out contexts, which no "
                                    "training dataset of any seed contains)")
    workers: int = setting(2, "worker processes (0: all in this process)")
    progress: bool = setting(True, "show a progress bar on stderr")
    fps: float = setting(5.0, "frames per second of the MP4s")


def context_seeds(seed: int, count: int, purpose: str) -> list[int]:
    """``count`` reset seeds for ``purpose`` (``demos`` or ``eval``) from ``seed``: independent streams."""
    state = np.random.SeedSequence([seed, PURPOSES[purpose]]).generate_state(count, dtype=np.uint32)
    return [int(s) for s in state]


def new_dataset_dir(root: Path, task: str, now: datetime | None = None) -> Path:
    """A new ``<root>/demos-<task>/<timestamp>/``; an existing directory is never reused."""
    return new_stamped_dir(Path(root) / f"demos-{task}", "run.root", root, now)


@dataclass(frozen=True)
class Job:
    index: int
    seed: int


_worker: dict[str, Any] = {}


def _init_worker(factory: EnvFactory, cfg: DemosConfig, out: Path) -> None:
    env = factory()
    if not isinstance(env.unwrapped, Demonstrates):
        raise ConfigError(f"task {type(env.unwrapped).__name__} has no demonstrator (skillforge.capabilities."
                          "Demonstrates); pick a task that lists `demonstrates: yes` in `skillforge show task=NAME`")
    _worker.update(env=env, cfg=cfg, out=out)


def _make_demo(job: Job) -> dict[str, Any]:
    env, cfg, out = _worker["env"], _worker["cfg"], _worker["out"]
    rng = np.random.default_rng(job.seed)
    demo = None
    for _ in range(RETRIES):
        env.reset(seed=job.seed)
        demo = env.unwrapped.demonstrate(cfg.frames, cfg.viewing_size, rng)
        if demo.success:
            break
    return write_demo(out / f"demo_{job.index:04d}", demo, job.seed, fps=cfg.fps)


def generate(factory: EnvFactory, task: str, cfg: DemosConfig, root: Path) -> Path:
    """Film ``cfg.n`` demonstrations into a new directory under ``root``; returns it."""
    if cfg.n < 2 or not 0 <= cfg.validation < cfg.n:
        raise ConfigError(f"demos: n={cfg.n} must be at least 2 and validation={cfg.validation} in [0, n)")
    if cfg.purpose not in PURPOSES:
        raise ConfigError(f"demos: purpose={cfg.purpose!r} is not one of {', '.join(PURPOSES)}")
    if cfg.frames < 2:
        raise ConfigError(f"demos: frames={cfg.frames} must be at least 2")
    if cfg.views:
        factory = factory.with_overrides(f"task.views.names=[{','.join(cfg.views)}]")
    out = new_dataset_dir(root, task)
    seeds = context_seeds(cfg.seed, cfg.n, cfg.purpose)
    jobs = [Job(index=k, seed=s) for k, s in enumerate(seeds)]
    bar = tqdm(total=len(jobs), desc="demos", unit="demo", disable=not cfg.progress, dynamic_ncols=True)
    entries = []
    if cfg.workers <= 0:
        _init_worker(factory, cfg, out)
        for job in jobs:
            entries.append(_make_demo(job))
            bar.update()
    else:
        context = mp.get_context("spawn")
        with context.Pool(min(cfg.workers, len(jobs)), initializer=_init_worker, initargs=(factory, cfg, out)) as pool:
            for entry in pool.imap_unordered(_make_demo, jobs):
                entries.append(entry)
                bar.update()
    bar.close()
    done = [e["id"] for e in entries if e["success"]]
    if len(done) < 2:
        raise DatasetError(f"the demonstrator succeeded in {len(done)} of {cfg.n} contexts; the dataset in {out} is "
                           "unusable: check the task's config")
    order = np.random.default_rng([cfg.seed, 1]).permutation(sorted(done)).tolist()
    validation = min(cfg.validation, len(order) - 2)
    split = {"train": sorted(order[validation:]), "validation": sorted(order[:validation])}
    first = min(entries, key=lambda e: e["id"])
    header = {"task": task, "views": first["views"], "frames": cfg.frames, "image_size": first["image_size"],
              "viewing_size": cfg.viewing_size, "seed": cfg.seed, "purpose": cfg.purpose, "n": cfg.n,
              "failed": sorted(e["id"] for e in entries if not e["success"]),
              "task_config": factory.config.get("task", {}), "overrides": list(factory.overrides),
              "created": datetime.now().isoformat(timespec="seconds")}
    write_index(out, header, entries, split)
    return out
