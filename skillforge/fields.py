"""Typed config fields with a help line: what every component's config dataclass is made of.

    @dataclass(kw_only=True)
    class MyTaskConfig(TaskConfig):
        radius: float = setting(0.02, "success when the TCP is this close (m)")

``skillforge show`` prints the help beside each key; a list default is copied per instance.
"""

from __future__ import annotations

from dataclasses import field
from typing import Any


def setting(default: Any, help_text: str) -> Any:
    """A dataclass field with ``default`` and its one-line ``help_text``."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help_text})
    return field(default=default, metadata={"help": help_text})
