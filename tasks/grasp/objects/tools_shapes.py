"""Validation tools in the shapes the test and selection tools lack: for choosing families, expert fixes and policies.

Flat blades with offset handles, bent and cranked bars, long flat bodies and hollow frames, drawn like
``tools.py`` (catalogue sizes and masses, lying as on a tray floor). Every choice about those shapes may
look at this set; ``tools_heldout`` holds other tools of the same kinds that no choice looks at.

A tool that rests on two supports of unequal height (a trowel on its blade and its handle's butt, a saw on
its handle and its frame) is drawn resting on both: the trowels' handles slope down to the floor, and the
saw and the square are drawn flat, then rolled about the line they rest on until the far side touches.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import numpy as np

from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel, quat_to_mat
from skillforge.tasks.grasp.objects.parts import Vec, block, disc, faceted_rod, plate, rod
from skillforge.tasks.grasp.objects.tools import (
    ALUMINIUM,
    DARK_STEEL,
    RED_GRIP,
    RUBBER_GRIP,
    STEEL,
    WOOD,
    Drawing,
    build_tool,
)

BRASS = {"rgba": (0.78, 0.62, 0.28, 1.0), "relative_density": 8500.0}
VIAL = {"rgba": (0.55, 0.85, 0.25, 1.0), "relative_density": 1200.0}  # acrylic vial blocks, seen through the windows
BLUE_STEEL = {"rgba": (0.16, 0.22, 0.35, 1.0), "relative_density": 7850.0}  # painted frames and bars

SHAPE_CATEGORIES: dict[str, tuple[str, ...]] = {
    "offset_blade": ("pointing_trowel", "notched_trowel"),
    "bent_bar": ("nail_puller", "hex_key_large"),
    "long_flat": ("box_level", "steel_rule"),
    "frame": ("coping_saw", "speed_square"),
}
SHAPE_TOOLS: tuple[str, ...] = tuple(name for names in SHAPE_CATEGORIES.values() for name in names)


def tool(name: str) -> ObjectModel:
    """Build one validation-shape tool by name (see ``SHAPE_TOOLS``)."""
    return build_tool(name, _DRAWINGS, SHAPE_CATEGORIES)


def _rolled(parts: list[GeomPart], angle: float) -> list[GeomPart]:
    """The parts turned by ``angle`` about the x axis: a tool drawn flat, tipped onto the line it rests on."""
    turn = np.array([np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0])
    rotation = quat_to_mat(tuple(turn))
    rolled = []
    for part in parts:
        if part.kind == "mesh":  # turn the vertices themselves: a mesh geom stays unrotated, as parts.py makes it
            vertices = (part.vertices @ part.rotation.T + part.pos) @ rotation.T
            rolled.append(dataclasses.replace(part, vertices=vertices, pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)))
        else:
            quat = np.zeros(4)
            mujoco.mju_mulQuat(quat, turn, np.asarray(part.quat))
            rolled.append(dataclasses.replace(part, pos=tuple(rotation @ np.asarray(part.pos)), quat=tuple(quat)))
    return rolled


def _roll_to_touch(reach: float, height: float, drop: float) -> float:
    """The roll (rad, negative: +y goes down) that brings a point ``reach`` out along y and ``height`` above the
    roll axis to ``drop`` below it: a = -roll solves reach·sin a - height·cos a = drop."""
    return -float(np.arcsin(drop / np.hypot(reach, height)) + np.arctan2(height, reach))


def _cranked_handle(foot: Vec, knee: Vec, butt_x: float, radius: float, grip: dict) -> list[GeomPart]:
    """A trowel's shank from its foot on the blade up to the knee, then a ferrule and a handle sloping back down until
    its butt touches the floor: how a trowel lies on a bench, on its blade and the end of its handle."""
    knee = np.asarray(knee, float)
    butt = np.array([butt_x, 0.0, radius])
    toward_butt = (butt - knee) / np.linalg.norm(butt - knee)
    ferrule_end = knee + 0.022 * toward_butt
    return [rod(foot, knee, 0.004, **STEEL),  # the cranked shank (a forged 8 mm bar)
            rod(knee, ferrule_end, 0.75 * radius, kind="cylinder", **BRASS),
            rod(ferrule_end, butt, radius, **grip)]


def _pointing_trowel() -> Drawing:
    blade = plate([(0.140, 0.0), (0.0, 0.035), (0.0, -0.035)], 0.0, 0.002, **STEEL)  # 1.5 mm blade drawn 2 mm
    parts = [blade, *_cranked_handle((0.035, 0, 0.006), (-0.008, 0, 0.050), -0.130, 0.015, WOOD)]
    return parts, 0.25, 0.7, ("5-1/2 in brick pointing trowel, wood handle: blade 140 x 70 mm, handle Ø30 mm raised 50 mm "
                              "at the ferrule, 0.285 m overall, 0.25 kg")


def _notched_trowel() -> Drawing:
    blade = block((0.0575, 0, 0.001), (0.115, 0.060, 0.002), **STEEL)  # square notches along the edges not cut
    grip = {**RED_GRIP, "relative_density": 1100.0}
    parts = [blade, *_cranked_handle((0.020, 0, 0.006), (-0.006, 0, 0.042), -0.118, 0.016, grip)]
    return parts, 0.22, 0.8, ("4-1/2 x 2-3/8 in (115 x 60 mm) notched margin trowel, soft-grip handle Ø32 mm on a "
                              "cranked shank: 0.25 m overall, 0.22 kg")


def _nail_puller() -> Drawing:
    radius = 0.014 / np.sqrt(3)  # 14 mm across flats; a flat lies on the floor, so the bar's axis is 7 mm up
    axis_z = 0.007
    claw_z = (0.0, 0.007, 0.009, 0.016)  # the claw is 16 mm wide across the bend; its V splits it 2 mm apart
    parts = [faceted_rod((-0.125, 0, axis_z), (0.115, 0, axis_z), radius, **BLUE_STEEL),
             faceted_rod((0.115, 0, axis_z), (0.132, 0.012, axis_z), radius, **BLUE_STEEL),  # the sharp bend
             plate([(0.125, 0.006), (0.141, 0.010), (0.138, 0.028), (0.127, 0.027)], claw_z[0], claw_z[3], **STEEL),
             plate([(0.127, 0.027), (0.138, 0.028), (0.131, 0.048), (0.125, 0.047)], *claw_z[:2], **STEEL),  # tines
             plate([(0.127, 0.027), (0.138, 0.028), (0.131, 0.048), (0.125, 0.047)], *claw_z[2:], **STEEL),
             plate([(-0.125, 0.007), (-0.125, -0.007), (-0.150, -0.010), (-0.150, 0.010)], 0.0, 0.008, **STEEL)]
    return parts, 0.40, 0.6, ("12 in cat's paw nail puller, 14 mm hex bar, on its side: 0.29 m, claw bent 90° and "
                              "forked (48 mm out, 16 mm wide), flattened pry end 20 mm, 0.40 kg")


def _hex_key_large() -> Drawing:
    radius = 0.012 / np.sqrt(3)  # 12 mm across flats, a flat down
    axis_z = 0.006
    corner_x = 0.100 - radius
    parts = [faceted_rod((-0.100, 0, axis_z), (corner_x, 0, axis_z), radius, **STEEL),
             faceted_rod((corner_x, -radius, axis_z), (corner_x, 0.060 - radius, axis_z), radius, **STEEL)]
    return parts, 0.25, 0.5, "12 mm long-arm L hex key, lying flat: arms 200 and 60 mm, 0.25 kg (the steel's volume)"


def _box_level() -> Drawing:
    body = {**ALUMINIUM, "relative_density": 700.0}  # a 1.5 mm wall box profile with a web: a quarter of it metal
    cap = {**RUBBER_GRIP, "relative_density": 600.0}
    parts = [block((0, 0, 0.0125), (0.276, 0.055, 0.025), **body),
             block((-0.144, 0, 0.0125), (0.012, 0.055, 0.025), **cap),  # end caps, flush with the profile
             block((0.144, 0, 0.0125), (0.012, 0.055, 0.025), **cap),
             block((0, 0, 0.013), (0.050, 0.024, 0.025), **VIAL),  # the level vial's window, 1 mm proud
             disc((-0.105, 0, 0.013), 0.011, 0.025, **VIAL),  # plumb vials near the ends
             disc((0.105, 0, 0.013), 0.011, 0.025, **VIAL)]
    return parts, 0.30, 0.6, ("300 mm aluminium box-beam level, 55 x 25 mm profile, lying on a broad face, "
                              "three vials: 0.30 kg")


def _steel_rule() -> Drawing:
    parts = [block((0, 0, 0.0015), (0.300, 0.030, 0.003), **STEEL)]  # 1.2 mm drawn 3 mm: thin boxes tunnel
    return parts, 0.09, 0.5, "300 mm stainless steel rule, 30 x 1.2 mm (drawn 3 mm thick): 0.09 kg"


def _coping_saw() -> Drawing:
    """Drawn flat with the blade and the handle's axis on the x axis, then rolled onto the frame's back edge."""
    throat, span, bar = 0.125, 0.165, (0.010, 0.005)  # frame bar 10 mm in its plane, 5 mm thick
    frame = [block((0.0, throat / 2, 0), (bar[0], throat + bar[0], bar[1]), **BLUE_STEEL),  # the arms
             block((span, throat / 2, 0), (bar[0], throat + bar[0], bar[1]), **BLUE_STEEL),
             block((span / 2, throat, 0), (span + bar[0], bar[0], bar[1]), **BLUE_STEEL)]  # the back
    blade = [block((span / 2, 0, 0), (span - 0.010, 0.003, 0.002), **DARK_STEEL),  # 0.5 mm drawn 2 mm
             rod((-0.024, 0, 0), (0.012, 0, 0), 0.003, kind="cylinder", **STEEL),  # the spigots holding it
             rod((span - 0.012, 0, 0), (span + 0.014, 0, 0), 0.003, kind="cylinder", **STEEL)]
    handle = [rod((-0.024, 0, 0), (-0.008, 0, 0), 0.010, kind="cylinder", **BRASS),
              rod((-0.120, 0, 0), (-0.024, 0, 0), 0.014, kind="cylinder", **WOOD)]
    roll = _roll_to_touch(throat + bar[0] / 2, -bar[1] / 2, 0.014)  # the back's outer lower edge to the floor
    parts = _rolled([*frame, *blade, *handle], roll)
    return parts, 0.30, 0.6, ("coping saw, 6-1/2 in (165 mm) blade, 125 mm throat, 10 x 5 mm steel frame, Ø28 mm "
                              "wooden handle, lying flat: 0.30 x 0.14 m, 0.30 kg")


def _speed_square() -> Drawing:
    """A hollow triangle of three 20 mm aluminium bands; the fence reaches 6 mm below them, so the square lies
    on the fence's lower edge and the far corner: drawn flat, then rolled onto them."""
    leg, band, thick = 0.178, 0.020, 0.004
    outer = np.array([(0.0, 0.0), (leg, 0.0), (0.0, leg)])
    inradius = leg * (2 - np.sqrt(2)) / 2
    inner = inradius + (1 - band / inradius) * (outer - inradius)  # the cut-out, each side 20 mm in
    bands = [plate([outer[i], outer[j], inner[j], inner[i]], 0.0, thick, **ALUMINIUM)
             for i, j in ((0, 1), (1, 2), (2, 0))]
    fence = block((leg / 2, -0.003, 0.002), (leg, 0.006, 0.016), **ALUMINIUM)  # 6 mm below the bands, 6 above
    return _rolled([*bands, fence], -np.arctan2(0.006, leg)), 0.16, 0.5, (
        "7 in (178 mm) aluminium rafter (speed) square, cast, hollow: legs 178 mm, hypotenuse 252 mm, 20 mm bands "
        "4 mm thick, fence 16 mm tall, lying flat: 0.16 kg")


_DRAWINGS: dict[str, Callable[[], Drawing]] = {
    "pointing_trowel": _pointing_trowel, "notched_trowel": _notched_trowel,
    "nail_puller": _nail_puller, "hex_key_large": _hex_key_large,
    "box_level": _box_level, "steel_rule": _steel_rule,
    "coping_saw": _coping_saw, "speed_square": _speed_square,
}
