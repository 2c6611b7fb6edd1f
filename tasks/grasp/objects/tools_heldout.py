"""The held-out tools: construction tools that no choice in this project looks at, for the grasp result alone.

Drawn like ``tools.py`` (catalogue sizes and masses, lying as on a tray floor), in the kinds the test tools
lack (flat blades with offset handles, bent and cranked bars, long flat bodies, hollow frames) and a few
common ones. No recipe, family, expert change, checkpoint or threshold is chosen on this set: it is read
once per shipped policy, and its table is the grasp policy's generalization result. ``tools_shapes`` is
the validation set of the same kinds.
"""

from __future__ import annotations

from collections.abc import Callable

from skillforge.tasks.grasp.objects.model import ObjectModel, centered
from skillforge.tasks.grasp.objects.tools import Drawing

HELDOUT_CATEGORIES: dict[str, tuple[str, ...]] = {}
HELDOUT_TOOLS: tuple[str, ...] = tuple(name for names in HELDOUT_CATEGORIES.values() for name in names)

_DRAWINGS: dict[str, Callable[[], Drawing]] = {}


def tool(name: str) -> ObjectModel:
    """Build one held-out tool by name (see ``HELDOUT_TOOLS``)."""
    parts, mass, friction, description = _DRAWINGS[name]()
    category = next(c for c, names in HELDOUT_CATEGORIES.items() if name in names)
    return ObjectModel(name=name, category=category, parts=centered(parts), mass=mass,
                       friction=(friction, 0.005, 0.0001), description=description)
