"""Validation tools in the shapes the test and selection tools lack: for choosing families, expert fixes and policies.

Flat blades with offset handles, bent and cranked bars, long flat bodies and hollow frames, drawn like
``tools.py`` (catalogue sizes and masses, lying as on a tray floor). Every choice about those shapes may
look at this set; ``tools_heldout`` holds other tools of the same kinds that no choice looks at.
"""

from __future__ import annotations

from collections.abc import Callable

from skillforge.tasks.grasp.objects.model import ObjectModel, centered
from skillforge.tasks.grasp.objects.tools import Drawing

SHAPE_CATEGORIES: dict[str, tuple[str, ...]] = {}
SHAPE_TOOLS: tuple[str, ...] = tuple(name for names in SHAPE_CATEGORIES.values() for name in names)

_DRAWINGS: dict[str, Callable[[], Drawing]] = {}


def tool(name: str) -> ObjectModel:
    """Build one validation-shape tool by name (see ``SHAPE_TOOLS``)."""
    parts, mass, friction, description = _DRAWINGS[name]()
    category = next(c for c, names in SHAPE_CATEGORIES.items() if name in names)
    return ObjectModel(name=name, category=category, parts=centered(parts), mass=mass,
                       friction=(friction, 0.005, 0.0001), description=description)
