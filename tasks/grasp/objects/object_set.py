"""Named, indexable object sets and the one entry point that makes them from a spec string.

Sets build their objects on first use and keep them: a 1,000-object procedural set costs nothing until
an episode asks for five of its objects.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator, Sequence
from typing import overload

import numpy as np

from skillforge.errors import ConfigError
from skillforge.tasks.grasp.objects import random_objects, tools, tools_fresh, tools_heldout, tools_shapes
from skillforge.tasks.grasp.objects.model import ObjectModel

SPECS = ("random", "random_heldout", "tools", "tools_all", "tools_train", "tools_select", "tools_shapes",
         "tools_heldout", "tools_fresh", "dir:PATH")


class ObjectSet:
    """A named set of objects, built lazily by name.

    Example:
        >>> objects = load_object_set("random", seed=3)
        >>> five = objects.sample(np.random.default_rng(0), 5)
    """

    def __init__(self, name: str, names: Sequence[str], build: Callable[[str], ObjectModel]) -> None:
        self.name = name
        self._names = list(names)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._build = build
        self._built: dict[str, ObjectModel] = {}

    def __len__(self) -> int:
        return len(self._names)

    @overload
    def __getitem__(self, index: int) -> ObjectModel: ...

    @overload
    def __getitem__(self, index: slice) -> list[ObjectModel]: ...

    def __getitem__(self, index: int | slice) -> ObjectModel | list[ObjectModel]:
        if isinstance(index, slice):
            return [self.get(n) for n in self._names[index]]
        return self.get(self._names[index])

    def __iter__(self) -> Iterator[ObjectModel]:
        return (self.get(n) for n in self._names)

    def __repr__(self) -> str:
        return f"ObjectSet({self.name!r}, {len(self)} objects)"

    def names(self) -> list[str]:
        """Object names in set order."""
        return list(self._names)

    def get(self, name: str) -> ObjectModel:
        """The object called ``name``; an unknown name raises a ConfigError naming a few valid ones."""
        if name not in self._index:
            close = difflib.get_close_matches(name, self._names, n=3)
            shown = ", ".join(close or self._names[:5]) + ("" if close or len(self) <= 5 else ", ...")
            hint = f"did you mean {shown}?" if close else f"it has {len(self)}: {shown}"
            raise ConfigError(f"object set {self.name!r} has no object {name!r}; {hint}")
        if name not in self._built:
            self._built[name] = self._build(name)
        return self._built[name]

    def sample(self, rng: np.random.Generator, n: int) -> list[ObjectModel]:
        """``n`` objects drawn with ``rng``: all different while ``n <= len(self)``, with repeats beyond."""
        picks = rng.choice(len(self), size=n, replace=n > len(self))
        return [self[int(i)] for i in picks]


def load_object_set(spec: str, *, seed: int = 0, mesh_scale: float = 1.0, density: float = 600.0,
                    revision: int = 1) -> ObjectSet:
    """The object set named by ``spec``: one of SPECS (random, random_heldout, the tool sets, or dir:PATH).

    ``seed`` and ``revision`` pick the procedural family (random sets only); ``mesh_scale`` (file units to metres) and
    ``density`` (kg/m³, for files that give no mass) apply to ``dir:`` folders only.
    """
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"object set seed must be a non-negative integer, got {seed!r}")
    if not mesh_scale > 0 or not density > 0:
        raise ConfigError(f"mesh_scale and density must be positive, got mesh_scale={mesh_scale}, density={density}")
    if revision not in random_objects.REVISIONS:
        raise ConfigError(f"random family revision {revision!r} is unknown (task.objects.random_revision); valid: "
                          f"{', '.join(map(str, random_objects.REVISIONS))}")
    if spec in ("random", "random_heldout"):
        indices = random_objects.TRAIN_INDICES if spec == "random" else random_objects.HELDOUT_INDICES
        return ObjectSet(spec, [f"random_{i:04d}" for i in indices],
                         lambda name: random_objects.random_object(int(seed), int(name.rsplit("_", 1)[1]), revision))
    if spec in ("tools", "tools_all", "tools_train", "tools_select"):
        names = {"tools": tools.TEST_TOOLS, "tools_all": tools.ALL_TOOLS, "tools_train": tools.TRAIN_TOOLS,
                 "tools_select": tools.TRAIN_TOOLS + tools.SELECTION_TOOLS}[spec]
        return ObjectSet(spec, names, tools.tool)
    if spec == "tools_shapes":
        return ObjectSet(spec, tools_shapes.SHAPE_TOOLS, tools_shapes.tool)
    if spec == "tools_heldout":
        return ObjectSet(spec, tools_heldout.HELDOUT_TOOLS, tools_heldout.tool)
    if spec == "tools_fresh":
        return ObjectSet(spec, tools_fresh.FRESH_TOOLS, tools_fresh.tool)
    if spec.startswith("dir:"):
        from skillforge.tasks.grasp.objects.mesh_dir import load_mesh_dir

        loaded = {obj.name: obj for obj in load_mesh_dir(spec[4:], mesh_scale=mesh_scale, density=density)}
        return ObjectSet(spec, list(loaded), loaded.__getitem__)
    raise ConfigError(f"unknown object set {spec!r}; valid: {', '.join(SPECS)}")
