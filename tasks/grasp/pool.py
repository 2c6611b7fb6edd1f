"""Which objects an episode gets: the object sets, and pools of them compiled into the model together.

A pool is a handful of objects compiled at once; an episode draws its objects from the pool and
the pool is redrawn from the set every ``pool_episodes`` episodes, so most resets need no compile.
Each episode's objects are still a uniform draw from the set; consecutive episodes share a pool.
A reset with a seed always draws a new pool, so a seed alone fixes what an episode holds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from skillforge.errors import ConfigError
from skillforge.tasks.grasp.config import GraspConfig
from skillforge.tasks.grasp.scene import GraspObject


class ObjectCatalog(Protocol):
    """What the env needs of ``skillforge.tasks.grasp.objects.ObjectSet``."""

    name: str

    def __len__(self) -> int: ...

    def names(self) -> list[str]: ...

    def get(self, name: str) -> GraspObject: ...

    def sample(self, rng: np.random.Generator, n: int) -> list[GraspObject]: ...


class ObjectSource:
    """The configured set (targets) and the ``random`` set distractors come from, loaded when first needed."""

    def __init__(self, targets: ObjectCatalog, distractors: ObjectCatalog | Callable[[], ObjectCatalog]) -> None:
        self.targets = targets
        self._distractors = distractors

    @classmethod
    def from_config(cls, config: GraspConfig) -> ObjectSource:
        from skillforge.tasks.grasp.objects import load_object_set

        def load(spec: str) -> ObjectCatalog:
            try:
                return load_object_set(spec, seed=config.objects.family_seed, mesh_scale=config.objects.mesh_scale,
                                       density=config.objects.density, revision=config.objects.random_revision)
            except ConfigError:
                raise
            except Exception as exc:
                raise ConfigError(f"task.objects={spec}: the object set does not load: {exc}") from exc

        targets = load(config.objects.set)
        return cls(targets, targets if config.objects.set == "random" else (lambda: load("random")))

    @property
    def distractors(self) -> ObjectCatalog:
        if callable(self._distractors) and not hasattr(self._distractors, "sample"):
            self._distractors = self._distractors()
        return self._distractors  # type: ignore[return-value]


def _draw(catalog: ObjectCatalog, rng: np.random.Generator, n: int) -> list[GraspObject]:
    """``n`` objects, without repeats until the set runs out."""
    drawn: list[GraspObject] = []
    while len(drawn) < n:
        drawn += catalog.sample(rng, min(n - len(drawn), len(catalog)))
    return drawn


def _requested(config: GraspConfig, options: dict[str, Any]) -> tuple[tuple[str, ...] | None, int]:
    """The named objects and the distractor count a reset asks for, checked against the observation's rows."""
    named = options.get("objects")
    if named is not None:
        if isinstance(named, str) or not all(isinstance(n, str) for n in named) or not named:
            raise ConfigError(f"reset option objects={named!r} must be a non-empty list of object names")
        named = tuple(named)
    k = int(options.get("distractors", config.objects.distractors))
    if k < 0:
        raise ConfigError(f"reset option distractors={k} must be >= 0")
    total = (len(named) if named else config.objects.count) + k
    if total > config.max_objects:
        raise ConfigError(f"a reset asks for {total} objects but observations hold task.objects.count + "
                          f"task.objects.distractors = {config.max_objects}; raise one of them")
    return named, k


@dataclass
class ObjectPool:
    """Objects compiled into the current model: targets first, then distractors."""

    objects: list[GraspObject]
    n_targets: int
    named: tuple[str, ...] | None = None  # the names an evaluation reset asked for
    episodes: int = field(default=0)  # episodes served so far

    @classmethod
    def empty(cls) -> ObjectPool:
        return cls([], 0)

    @property
    def n_distractors(self) -> int:
        return len(self.objects) - self.n_targets

    def next_for(self, source: ObjectSource, config: GraspConfig, rng: np.random.Generator,
                 options: dict[str, Any], *, fresh: bool) -> ObjectPool:
        """This pool if it can serve the reset, else a newly drawn one (``fresh`` forces a new one)."""
        named, k = _requested(config, options)
        reusable = (not fresh and self.objects and self.episodes < config.objects.pool_episodes and self.named == named
                    and self.n_distractors >= k and (named is not None or self.n_targets >= config.objects.count))
        if reusable:
            return self
        if named is not None:
            known = set(source.targets.names())
            unknown = [n for n in named if n not in known]
            if unknown:
                listing = ", ".join(sorted(known)[:12]) + (", ..." if len(known) > 12 else "")
                raise ConfigError(f"reset option objects: {', '.join(unknown)} not in object set "
                                  f"'{source.targets.name}' (task.objects={config.objects.set}; it has {listing})")
            targets = [source.targets.get(n) for n in named]
        else:
            targets = _draw(source.targets, rng, max(config.objects.count, min(config.objects.pool_size, len(source.targets))))
        distractors = _draw(source.distractors, rng, max(k, config.objects.pool_size)) if k else []
        return ObjectPool([*targets, *distractors], len(targets), named)

    def draw(self, rng: np.random.Generator, config: GraspConfig,
             options: dict[str, Any]) -> tuple[list[int], list[int]]:
        """Slots of this episode's targets and distractors."""
        named, k = _requested(config, options)
        self.episodes += 1
        if named is not None:
            targets = list(range(len(named)))
        else:
            targets = [int(i) for i in rng.choice(self.n_targets, config.objects.count, replace=False)]
        distractors = [self.n_targets + int(i) for i in rng.choice(self.n_distractors, k, replace=False)]
        return targets, distractors
