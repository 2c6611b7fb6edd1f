"""A second held-out tool set, drawn after ``tools_heldout`` had been read four times (docs/RESULTS.md).

``tools_heldout`` was read once per shipped policy and never chosen on, but four reads of one set are four
looks; these eight tools, in the same four kinds (flat blades with offset handles, bent bars, long flat bodies,
hollow frames), are the next policy's first. Drawn like ``tools.py`` (catalogue sizes and masses, lying as on a
tray floor); no tool here shares a name or a drawing with another set. No recipe, family, expert change,
checkpoint or threshold is chosen on this set.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise

import numpy as np

from skillforge.tasks.grasp.objects.model import ObjectModel
from skillforge.tasks.grasp.objects.parts import block, disc, oval, plate, rod
from skillforge.tasks.grasp.objects.tools import ALUMINIUM, DARK_STEEL, RUBBER_GRIP, STEEL, WOOD, Drawing, build_tool

STAINLESS = {"rgba": (0.80, 0.81, 0.83, 1.0), "relative_density": 7900.0}
SPACER_GREY = {"rgba": (0.35, 0.36, 0.38, 1.0), "relative_density": 950.0}  # polypropylene
HICKEY_RED = {**DARK_STEEL, "rgba": (0.65, 0.15, 0.12, 1.0)}

FRESH_CATEGORIES: dict[str, tuple[str, ...]] = {
    "offset_blade": ("concrete_edger", "gauging_trowel"),
    "bent_bar": ("brick_jointer", "rebar_hickey"),
    "long_flat": ("flat_file", "aluminium_angle"),
    "frame": ("hacksaw", "wheel_spacer"),
}
FRESH_TOOLS: tuple[str, ...] = tuple(name for names in FRESH_CATEGORIES.values() for name in names)


def tool(name: str) -> ObjectModel:
    """Build one tool of this set by name (see ``FRESH_TOOLS``)."""
    return build_tool(name, _DRAWINGS, FRESH_CATEGORIES)


def _concrete_edger() -> Drawing:
    parts = [block((0, 0, 0.001), (0.152, 0.076, 0.002), **STAINLESS),  # 6 x 3 in blade
             rod((-0.076, -0.032, 0.006), (0.076, -0.032, 0.006), 0.006, kind="cylinder", **STAINLESS),  # the lip
             block((0.040, 0.006, 0.016), (0.012, 0.018, 0.028), **ALUMINIUM),  # the handle's two posts
             block((-0.040, 0.006, 0.016), (0.012, 0.018, 0.028), **ALUMINIUM),
             rod((-0.058, 0.006, 0.044), (0.058, 0.006, 0.044), 0.014, **WOOD)]
    return parts, 0.45, 0.7, ("6 x 3 in stainless concrete edger: blade 152 x 76 mm, 3/8 in radius lip along one "
                              "edge, wooden handle Ø28 mm on two posts, 0.45 kg")


def _gauging_trowel() -> Drawing:
    nose = [(0.180 - 0.0375 + 0.0375 * np.cos(a), 0.0375 * np.sin(a)) for a in np.linspace(-np.pi / 2, np.pi / 2, 7)]
    outline = [(0.0, -0.0375), *nose, (0.0, 0.0375)]  # rectangular blade with a round nose
    parts = [plate(outline, 0.0, 0.002, **STEEL),
             rod((0.020, 0, 0.004), (-0.005, 0, 0.036), 0.004, **STEEL),  # the offset shank from the heel
             rod((-0.005, 0, 0.036), (-0.020, 0, 0.036), 0.009, kind="cylinder", **STEEL),  # ferrule
             rod((-0.020, 0, 0.036), (-0.130, 0, 0.036), 0.014, kind="cylinder", **WOOD)]
    # As a margin trowel: the steel blade outweighs the raised handle, so it rests on the blade alone.
    return parts, 0.25, 0.7, ("7 x 3 in gauging trowel: round-nosed blade 180 x 75 mm, wooden handle Ø28 mm raised "
                              "36 mm on an offset shank, 0.31 m overall, 0.25 kg")


def _brick_jointer() -> Drawing:
    r = 0.006  # Ø12 mm bar, bent into a flat S: a 5/8 in and a 1/2 in runner, the grip between them
    path = [(-0.125, -0.022), (-0.045, -0.022), (0.045, 0.022), (0.125, 0.022)]
    parts = [rod((*a, r), (*b, r), r, **STEEL) for a, b in pairwise(path)]
    return parts, 0.22, 0.6, "sled-less convex brick jointer, Ø12 mm steel bent into a flat S: 0.25 m x 56 mm, 0.22 kg"


def _rebar_hickey() -> Drawing:
    r = 0.0105  # Ø21 mm pipe handle
    parts = [rod((-0.160, 0, r), (0.110, 0, r), r, kind="cylinder", **HICKEY_RED),
             block((0.125, 0, 0.008), (0.030, 0.064, 0.016), **DARK_STEEL),  # the head plate, across the pipe
             rod((0.140, 0.024, 0.008), (0.172, 0.024, 0.008), 0.007, **DARK_STEEL),  # its two prongs
             rod((0.140, -0.024, 0.008), (0.172, -0.024, 0.008), 0.007, **DARK_STEEL)]
    return parts, 0.80, 0.6, ("#4 rebar hickey (bending tool): Ø21 mm pipe handle, forked head 64 mm across, 0.34 m, "
                              "0.80 kg")


def _flat_file() -> Drawing:
    blade = [(0.0, -0.010), (0.150, -0.010), (0.200, -0.007), (0.200, 0.007), (0.150, 0.010), (0.0, 0.010)]
    parts = [plate(blade, 0.0, 0.005, **DARK_STEEL),  # 8 in bastard file, 20 x 5 mm, tapering at the point
             block((-0.008, 0, 0.0025), (0.016, 0.008, 0.005), **DARK_STEEL),  # tang
             plate(oval((-0.064, 0.0), 0.096, 0.026), 0.0, 0.018, **WOOD)]  # a flat-sided wooden handle
    return parts, 0.19, 0.6, "8 in flat bastard file: blade 200 x 20 x 5 mm, wooden handle 96 mm, 0.31 m, 0.19 kg"


def _aluminium_angle() -> Drawing:
    t = 0.003  # 25 x 25 x 3 mm equal angle, 300 mm, lying on one flange with the other upright
    parts = [block((0, 0, t / 2), (0.300, 0.025, t), **ALUMINIUM),
             block((0, 0.0125 - t / 2, 0.0125 + t / 2), (0.300, t, 0.025 - t), **ALUMINIUM)]
    return parts, 0.12, 0.5, "300 mm of 25 x 25 x 3 mm aluminium angle (a straightedge offcut), 0.12 kg"


def _hacksaw() -> Drawing:
    w, t = 0.012, 0.006  # 12 x 6 mm flat steel frame, lying flat; the blade sits in its mid-plane
    frame = [((0.140, 0.0), (0.140, 0.090)), ((0.140, 0.090), (-0.125, 0.090)), ((-0.125, 0.090), (-0.125, 0.0))]
    parts = [block(((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, t / 2),
                   (abs(b[0] - a[0]) + w, abs(b[1] - a[1]) + w, t), **STEEL) for a, b in frame]
    parts += [block((0.008, 0, t / 2), (0.255, 0.012, 0.002), **DARK_STEEL),  # 10 in blade, 0.65 mm drawn 2 mm
              disc((0.135, 0, t / 2), 0.006, t, **STEEL), disc((-0.120, 0, t / 2), 0.006, t, **STEEL),  # wing nut, pin
              plate(oval((-0.165, 0.030), 0.070, 0.034), 0.0, 0.026, **RUBBER_GRIP)]  # the pistol grip, on its side
    return parts, 0.45, 0.6, "10 in (250 mm) hacksaw, lying flat: 0.35 m x 0.10 m, 12 x 6 mm frame, 0.45 kg"


def _wheel_spacer() -> Drawing:
    t, rim = 0.008, 0.0375  # a 75 mm rebar wheel spacer lying flat: rim, hub and four spokes, 8 mm thick
    corners = [(rim * np.cos(a), rim * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 13)]
    parts = [rod((*a, t / 2), (*b, t / 2), t / 2, **SPACER_GREY) for a, b in pairwise(corners)]
    parts += [disc((0, 0, t / 2), 0.010, t, **SPACER_GREY)]
    parts += [block((0.5 * (rim + 0.010) * np.cos(a), 0.5 * (rim + 0.010) * np.sin(a), t / 2),
                    (rim - 0.010, 0.004, t), yaw=float(a), **SPACER_GREY) for a in np.arange(4) * np.pi / 2]
    return parts, 0.02, 0.8, "75 mm rebar wheel spacer (40 mm cover), polypropylene, rim, hub and four spokes: 20 g"


_DRAWINGS: dict[str, Callable[[], Drawing]] = {
    "concrete_edger": _concrete_edger, "gauging_trowel": _gauging_trowel,
    "brick_jointer": _brick_jointer, "rebar_hickey": _rebar_hickey,
    "flat_file": _flat_file, "aluminium_angle": _aluminium_angle,
    "hacksaw": _hacksaw, "wheel_spacer": _wheel_spacer,
}
