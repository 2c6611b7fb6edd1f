"""The held-out tools: construction tools that no choice in this project looks at, for the grasp result alone.

Drawn like ``tools.py`` (catalogue sizes and masses, lying as on a tray floor), in the kinds the test tools
lack (flat blades with offset handles, bent and cranked bars, long flat bodies, hollow frames) and a few
common ones. No recipe, family, expert change, checkpoint or threshold is chosen on this set: it is read
once per shipped policy, and its table is the grasp policy's generalization result. ``tools_shapes`` is
the validation set of the same kinds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import Any

import mujoco
import numpy as np

from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel
from skillforge.tasks.grasp.objects.parts import block, disc, faceted_rod, plate, rod
from skillforge.tasks.grasp.objects.tools import ALUMINIUM, DARK_STEEL, RED_GRIP, STEEL, WOOD, Drawing, build_tool

MAGNESIUM = {"rgba": (0.70, 0.71, 0.70, 1.0), "relative_density": 1740.0}
VIAL_GREEN = {"rgba": (0.45, 0.85, 0.25, 1.0), "relative_density": 1000.0}  # spirit in an acrylic vial
RUST = {**DARK_STEEL, "rgba": (0.45, 0.3, 0.2, 1.0)}

HELDOUT_CATEGORIES: dict[str, tuple[str, ...]] = {
    "offset_blade": ("margin_trowel", "tuck_pointer"),
    "bent_bar": ("cats_paw", "flat_pry_bar"),
    "long_flat": ("torpedo_level", "magnesium_float"),
    "frame": ("junior_hacksaw", "rebar_stirrup"),
}
HELDOUT_TOOLS: tuple[str, ...] = tuple(name for names in HELDOUT_CATEGORIES.values() for name in names)


def tool(name: str) -> ObjectModel:
    """Build one held-out tool by name (see ``HELDOUT_TOOLS``)."""
    return build_tool(name, _DRAWINGS, HELDOUT_CATEGORIES)


def _strip(start: Sequence[float], end: Sequence[float], width: float, thickness: float, **style: Any) -> GeomPart:
    """A flat bar from ``start`` to ``end`` (centre line, not vertical), ``width`` kept level: a cranked end."""
    along = np.subtract(end, start, dtype=float)
    length = float(np.linalg.norm(along))
    across = np.cross((0.0, 0.0, 1.0), along)
    across /= np.linalg.norm(across)
    frame = np.c_[along / length, across, np.cross(along / length, across)]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, frame.ravel())
    return GeomPart(kind="box", size=(length / 2, width / 2, thickness / 2), pos=tuple(np.add(start, end) / 2),
                    quat=tuple(quat), **style)


def _margin_trowel() -> Drawing:
    parts = [block((0.0635, 0, 0.001), (0.127, 0.051, 0.002), **STEEL),  # 5 x 2 in blade
             rod((0.022, 0, 0.006), (-0.004, 0, 0.034), 0.004, **STEEL),  # the offset shank, riveted on the heel
             rod((-0.004, 0, 0.034), (-0.022, 0, 0.034), 0.0095, kind="cylinder", **STEEL),  # ferrule
             rod((-0.022, 0, 0.034), (-0.140, 0, 0.034), 0.014, kind="cylinder", **WOOD)]
    # The steel blade outweighs the raised wooden handle: the centre of mass sits over the blade, which rests alone.
    return parts, 0.20, 0.7, ("5 x 2 in margin trowel: blade 127 x 51 mm, wooden handle Ø28 mm raised 34 mm on an "
                              "offset shank, 0.27 m overall, 0.20 kg")


def _tuck_pointer() -> Drawing:
    parts = [block((0.0855, 0, 0.00125), (0.171, 0.013, 0.0025), **STEEL),  # 6-3/4 x 1/2 in blade
             rod((0.012, 0, 0.006), (-0.006, 0, 0.030), 0.004, **STEEL),  # offset shank
             rod((-0.006, 0, 0.030), (-0.020, 0, 0.028), 0.009, kind="cylinder", **STEEL),  # ferrule
             rod((-0.020, 0, 0.028), (-0.125, 0, 0.014), 0.014, kind="cylinder", **WOOD)]
    # Blade and handle weigh about the same, so the tool lies on the blade and the butt of the handle.
    return parts, 0.15, 0.7, ("6-3/4 x 1/2 in tuck pointer: blade 171 x 13 mm, offset wooden handle Ø28 mm, "
                              "0.30 m overall, 0.15 kg")


def _cats_paw() -> Drawing:
    hex_bar = {"radius": 0.0081, "sides": 6, **DARK_STEEL}  # 14 mm across flats, lying on a flat
    z = 0.007
    parts = [faceted_rod((-0.110, 0, z), (0.123, 0, z), **hex_bar),
             faceted_rod((0.115, -0.007, z), (0.115, 0.045, z), **hex_bar),  # the claw end bent through 90°
             block((0.112, 0.055, 0.004), (0.026, 0.022, 0.008), **DARK_STEEL),  # its cupped, notched claw
             faceted_rod((-0.108, 0, z), (-0.130, 0.011, z), **hex_bar),  # the other end, bent 27°
             block((-0.140, 0.016, 0.003), (0.024, 0.022, 0.006), yaw=0.47, **DARK_STEEL)]  # its flat claw
    return parts, 0.45, 0.6, "11 in (280 mm) cat's paw nail puller, 14 mm hex bar, claws bent in its plane: 0.45 kg"


def _flat_pry_bar() -> Drawing:
    width, t = 0.032, 0.005
    bend = {"radius": t / 2, "kind": "cylinder", **STEEL}  # rounds the upper bend (one on the floor rocks the bar)
    parts = [plate([(-0.140, 0.011), (-0.125, 0.016), (0.110, 0.016), (0.110, -0.016), (-0.125, -0.016),
                    (-0.140, -0.011)], 0.0, t, **STEEL),  # flat body with its chisel end, nail slot not cut
             _strip((0.110, 0, t / 2), (0.128, 0, 0.036), width, t, **STEEL),  # the cranked end, up 60°
             rod((0.128, -width / 2, 0.036), (0.128, width / 2, 0.036), **bend),
             _strip((0.128, 0, 0.036), (0.114, 0, 0.050), width, t, **STEEL)]  # its hooked, slotted tip
    return parts, 0.40, 0.6, ("12 in flat pry bar (Wonder Bar type), 32 x 5 mm spring steel, hooked end cranked up "
                              "50 mm: 0.27 m lying, 0.40 kg")


def _torpedo_level() -> Drawing:
    body = {**ALUMINIUM, "rgba": (0.85, 0.2, 0.15, 1.0), "relative_density": 1000.0}  # hollow painted extrusion
    outline = [(-0.1145, -0.022), (0.1145, -0.022), (0.1145, 0.004), (0.080, 0.022), (-0.080, 0.022),
               (-0.1145, 0.004)]  # bottom edge straight, top tapered: the torpedo
    parts = [plate(outline, 0.0, 0.022, **body),
             block((0, 0.010, 0.0115), (0.040, 0.010, 0.0230), **VIAL_GREEN),  # level vial
             block((0.090, -0.004, 0.0115), (0.010, 0.030, 0.0230), **VIAL_GREEN),  # plumb vial
             block((-0.082, -0.003, 0.0115), (0.030, 0.010, 0.0230), yaw=np.pi / 4, **VIAL_GREEN)]  # 45° vial
    return parts, 0.22, 0.6, "9 in (229 mm) magnetic torpedo level, on its side: 229 x 44 x 22 mm, 3 vials, 0.22 kg"


def _magnesium_float() -> Drawing:
    parts = [block((0, 0, 0.003), (0.254, 0.079, 0.006), **MAGNESIUM),  # 10 x 3-1/8 in blade
             block((0.050, 0, 0.017), (0.014, 0.022, 0.022), **ALUMINIUM),  # the handle's two posts
             block((-0.050, 0, 0.017), (0.014, 0.022, 0.022), **ALUMINIUM),
             rod((-0.068, 0, 0.043), (0.068, 0, 0.043), 0.015, **WOOD)]  # centred over the blade
    return parts, 0.34, 0.7, ("10 x 3-1/8 in magnesium hand float (concrete): blade 254 x 79 mm, wooden handle Ø30 mm "
                              "on two posts, 0.34 kg")


def _junior_hacksaw() -> Drawing:
    r = 0.003  # Ø6 mm spring-steel frame, all one rod lying on the floor; the blade sits on its mid-plane
    corners = [(0.076, 0.0), (0.084, 0.062), (0.072, 0.074), (-0.070, 0.074), (-0.084, 0.060), (-0.135, -0.008),
               (-0.120, -0.014), (-0.076, 0.0)]  # front pin, up, along the top, down the grip, back to the rear pin
    frame = [rod((*a, r), (*b, r), r, **STEEL) for a, b in pairwise(corners)]
    grip = rod((-0.102, 0.036, r), (-0.1335, -0.006, r), r * 1.02, **RED_GRIP)  # dipped PVC on the grip
    parts = [block((0, 0, r), (0.152, 0.006, 0.002), **DARK_STEEL),  # 6 in (150 mm) blade, 0.65 mm drawn 2 mm
             *frame, grip, disc((0.076, 0, r), 0.004, 2 * r, **STEEL), disc((-0.076, 0, r), 0.004, 2 * r, **STEEL)]
    return parts, 0.12, 0.6, "6 in (150 mm) junior hacksaw, lying flat: 0.225 m x 94 mm, Ø6 mm frame, 0.12 kg"


def _rebar_stirrup() -> Drawing:
    r = 0.00475  # #3 bar, Ø9.5 mm
    x, y = 0.0953, 0.0703  # centre line of a 200 x 150 mm (out to out) closed tie
    loop = [(-x, -y), (x, -y), (x, y), (-x, y), (-x, -y)]
    parts = [rod((*a, r), (*b, r), r, **RUST) for a, b in pairwise(loop)]
    hook = 0.075 / np.sqrt(2)  # two 135° hooks of 75 mm (6 d) into the tie, drawn side by side in its plane
    parts += [rod((-x + 0.008, y, r), (-x + 0.008 + hook, y - hook, r), r, **RUST),
              rod((-x, y - 0.008, r), (-x + hook, y - 0.008 - hook, r), r, **RUST)]
    return parts, 0.45, 0.7, ("#3 rebar closed stirrup (tie), 200 x 150 mm out to out, two 135° hooks of 75 mm: "
                              "0.81 m of 0.560 kg/m bar, 0.45 kg")


_DRAWINGS: dict[str, Callable[[], Drawing]] = {
    "margin_trowel": _margin_trowel, "tuck_pointer": _tuck_pointer,
    "cats_paw": _cats_paw, "flat_pry_bar": _flat_pry_bar,
    "torpedo_level": _torpedo_level, "magnesium_float": _magnesium_float,
    "junior_hacksaw": _junior_hacksaw, "rebar_stirrup": _rebar_stirrup,
}
