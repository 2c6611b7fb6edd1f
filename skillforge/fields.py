"""Typed config fields with a help line and their valid range: what every component's config dataclass is made of.

    @dataclass(kw_only=True)
    class MyTaskConfig(TaskConfig):
        radius: float = setting(0.02, "success when the TCP is this close (m)", above=0)
        mode: str = setting("fast", "how it runs", choices=("fast", "exact"))

``skillforge show`` prints the help beside each key; a list default is copied per instance. The range
(``at_least``, ``above``, ``at_most``, ``choices``) is checked for every field of every section in one place,
:func:`check_ranges`, when the config is composed: before any plugin builds anything or imports torch.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Range:
    """The values a field accepts; every bound optional. A list or tuple value is checked element by element."""

    at_least: float | None = None
    above: float | None = None
    at_most: float | None = None
    choices: tuple[Any, ...] | None = None

    def problem(self, key: str, value: Any) -> str | None:
        if value is None:
            return None
        if isinstance(value, (list, tuple)):
            return next((p for p in (self.problem(key, v) for v in value) if p), None)
        if self.choices is not None:
            return None if value in self.choices else \
                f"{key}={value!r} is not one of {', '.join(str(c) for c in self.choices)}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return None
        if isinstance(value, float) and not math.isfinite(value):
            return f"{key}={value} must be a finite number"
        if self.at_least is not None and value < self.at_least:
            return f"{key}={value} must be >= {self.at_least:g}"
        if self.above is not None and value <= self.above:
            return f"{key}={value} must be > {self.above:g}"
        if self.at_most is not None and value > self.at_most:
            return f"{key}={value} must be <= {self.at_most:g}"
        return None


def valid(help_text: str, *, at_least: float | None = None, above: float | None = None, at_most: float | None = None,
          choices: tuple[Any, ...] | None = None) -> dict[str, Any]:
    """Field metadata: its help line and, when any bound is given, its :class:`Range`."""
    meta: dict[str, Any] = {"help": help_text}
    if any(b is not None for b in (at_least, above, at_most, choices)):
        meta["range"] = Range(at_least, above, at_most, tuple(choices) if choices is not None else None)
    return meta


def setting(default: Any, help_text: str, *, at_least: float | None = None, above: float | None = None,
            at_most: float | None = None, choices: tuple[Any, ...] | None = None, training_only: bool = False) -> Any:
    """A dataclass field with ``default``, its one-line ``help_text`` and its valid range. ``training_only``: a
    training aid (a fixed pool of contexts, easier starts) that evaluation puts back to its default, so that a
    trained policy is judged on the task itself (:func:`training_aids`)."""
    meta = valid(help_text, at_least=at_least, above=above, at_most=at_most, choices=choices)
    if training_only:
        meta["training_only"] = True
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def training_aids(cls: type, prefix: str = "") -> dict[str, Any]:
    """The dotted keys of ``cls``'s training-only fields (and those of the dataclasses inside it), with defaults."""
    aids: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        if f.metadata.get("training_only"):
            aids[key] = f.default
        elif f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(kind := f.default_factory):
            aids.update(training_aids(kind, key + "."))
    return aids


def check_ranges(obj: Any, prefix: str) -> list[str]:
    """One message per field of the dataclass ``obj`` (and the dataclasses inside it) outside its range."""
    problems: list[str] = []
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        return problems
    for f in dataclasses.fields(obj):
        value, key = getattr(obj, f.name), f"{prefix}.{f.name}"
        bounds = f.metadata.get("range")
        if bounds is not None and (problem := bounds.problem(key, value)):
            problems.append(problem)
        problems += check_ranges(value, key)
    return problems
