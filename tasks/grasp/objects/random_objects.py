"""The procedural training family: 1,000 random objects, each a pure function of (seed, index).

The paper trains on 900 random objects and tests on tools it never saw; indices 0-899 are the training
set and 900-999 are held out. Objects are built on demand (no files, nothing downloaded): random
convex hulls, bent bars (L, V, U, Z), branched bars (T, +, F), dumbbells and mallets, blob chains
and flat plates; revision 2 (``task.objects.random_revision=2``) adds bladed objects, thin blades on compact bodies;
revision 3 adds blades with cranked handles, cranked bars, long flat bodies and hollow frames.

Every object stays graspable by an 88 mm jaw: all bars are at most 50 mm thick, all knobs and blobs at
most 70 mm across, and a hull's middle dimension is at most 70 mm (it rests on its flat side and shows
the jaw its middle dimension). Overall size 3-30 cm, the span of hand tools (the 0.40 m tray holds it).
Parts are made of materials (steel, aluminium, plastic, rubber, wood, foam), each with its density
range and its look: half the objects are one material, the others draw one per part, so a grey steel
head on a wooden handle is as heavy as it looks and a grasp must balance it. Mass is what the
materials weigh, kept within 0.05-1.5 kg; sliding friction 0.5-1.2.
"""

from __future__ import annotations

import colorsys
from collections.abc import Callable

import numpy as np

from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel, centered, parts_bounds
from skillforge.tasks.grasp.objects.parts import ball, block, plate, rod, yaw_quat

TRAIN_INDICES = range(900)
HELDOUT_INDICES = range(900, 1000)
SIZE_RANGE = (0.03, 0.30)  # largest extent (m)
MASS_RANGE = (0.05, 1.5)  # kg; the jaw holds 1.5 kg at the lowest friction with a margin (tools.py)
FRICTION_RANGE = (0.5, 1.2)
MAX_BAR = 0.05  # thickest bar (m)
MAX_KNOB = 0.07  # widest knob, blob or hull middle dimension (m)
BAR_KINDS = ("box", "capsule", "cylinder")


def random_object(seed: int, index: int, revision: int = 1) -> ObjectModel:
    """Object ``index`` of the family for ``seed``: the same pair (and revision) always gives the same object."""
    shares = family_shares(revision)
    rng = np.random.default_rng([seed, index])
    family = str(rng.choice(list(shares), p=list(shares.values())))
    parts = _fit_size(BUILDERS[family](rng, _Materials(rng)), rng)
    return ObjectModel(name=f"random_{index:04d}", category="random", parts=centered(parts),
                       mass=_mass(parts, rng), friction=(float(rng.uniform(*FRICTION_RANGE)), 0.005, 0.0001),
                       description=f"procedural {family} (seed {seed}, index {index})")


# name: density (kg/m³), hue, saturation and value ranges of its colour (HSV)
MATERIALS: dict[str, tuple[tuple[float, float], ...]] = {
    "steel": ((7700.0, 8000.0), (0.0, 1.0), (0.0, 0.08), (0.25, 0.7)),
    "aluminium": ((2600.0, 2800.0), (0.0, 1.0), (0.0, 0.06), (0.7, 0.88)),
    "plastic": ((900.0, 1400.0), (0.0, 1.0), (0.5, 0.9), (0.5, 0.95)),
    "rubber": ((1000.0, 1300.0), (0.0, 1.0), (0.0, 0.5), (0.08, 0.22)),
    "wood": ((450.0, 850.0), (0.05, 0.12), (0.35, 0.7), (0.4, 0.8)),
    "foam": ((40.0, 200.0), (0.0, 1.0), (0.15, 0.5), (0.7, 0.95)),
}


class _Materials:
    """What each part is made of: its density and colour.

    An object is one material (its parts a little varied in shade) or, half the time, a material per
    part: a steel head, a rubber grip. Densities are relative (``GeomPart.relative_density``) until
    :func:`_mass` weighs the whole.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.mixed = bool(rng.uniform() < 0.5)
        self.single = self._draw()

    def _draw(self) -> tuple[float, ...]:
        ranges = MATERIALS[str(self.rng.choice(list(MATERIALS)))]
        return tuple(float(self.rng.uniform(*r)) for r in ranges)

    def __call__(self) -> dict[str, object]:
        density, hue, sat, val = self._draw() if self.mixed else self.single
        hue = (hue + self.rng.uniform(-0.02, 0.02)) % 1.0
        val = float(np.clip(val + self.rng.uniform(-0.04, 0.04), 0.0, 1.0))
        return {"rgba": (*colorsys.hsv_to_rgb(hue, sat, val), 1.0), "relative_density": density}


def _mass(parts: list[GeomPart], rng: np.random.Generator) -> float:
    """What the parts' materials weigh, brought into MASS_RANGE (a random value just inside the bound crossed)."""
    mass = float(sum(p.relative_density * p.volume for p in parts))
    low, high = MASS_RANGE
    if mass > high:
        return float(rng.uniform(0.6, 1.0) * high)
    if mass < low:
        return float(rng.uniform(1.0, 1.5) * low)
    return mass


def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(np.log(low), np.log(high))))


def _fit_size(parts: list[GeomPart], rng: np.random.Generator) -> list[GeomPart]:
    """Scale an object whose largest extent is outside SIZE_RANGE to a random size just inside it.

    A random target, not the bound itself, so oversized drafts do not pile up at exactly 30 cm.
    Scaling down never hurts graspability; scaling up happens only to objects under 3 cm.
    """
    low, high = parts_bounds(parts)
    largest = float(np.max(high - low))
    if largest > SIZE_RANGE[1]:
        target = rng.uniform(0.6, 1.0) * SIZE_RANGE[1]
    elif largest < SIZE_RANGE[0]:
        target = rng.uniform(1.0, 1.5) * SIZE_RANGE[0]
    else:
        return parts
    return [p.scaled(target / largest) for p in parts]


def _bar(rng: np.random.Generator, start: np.ndarray, end: np.ndarray, thickness: float, style: dict) -> GeomPart:
    """A bar of one of the bar kinds between two points; box and cylinder ends overlap their neighbours."""
    kind = BAR_KINDS[rng.integers(len(BAR_KINDS))]
    if kind == "capsule":
        return rod(start, end, thickness / 2, **style)
    direction = (end - start) / np.linalg.norm(end - start)
    a, b = start - direction * thickness / 2, end + direction * thickness / 2
    if kind == "cylinder":
        return rod(a, b, thickness / 2, kind="cylinder", **style)
    height = thickness * rng.uniform(0.6, 1.0)  # flat-ish bars lie flat
    return block((a + b) / 2, (np.linalg.norm(b - a), thickness, height),
                 yaw=float(np.arctan2(direction[1], direction[0])), **style)


def _hull(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """The convex hull of 8-32 random points in a box, a ball or on a sphere, stretched to a random shape."""
    from scipy.spatial import ConvexHull

    length = _log_uniform(rng, *SIZE_RANGE)
    width = max(rng.uniform(0.3, 1.0) * min(length, MAX_KNOB), 0.016)
    height = max(rng.uniform(0.25, 1.0) * width, 0.016)
    n = int(rng.integers(8, 33))
    shape = rng.integers(3)
    if shape == 0:
        points = rng.uniform(-1, 1, (n, 3))
    else:
        points = rng.normal(size=(n, 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
        if shape == 1:
            points *= rng.uniform(0, 1, (n, 1)) ** (1 / 3)
    points *= np.array([length, width, height]) / np.ptp(points, axis=0)  # exactly the drawn extents
    hull = ConvexHull(points)
    return [GeomPart(kind="mesh", vertices=points[hull.vertices], **colour())]


def _chain(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """2-4 bars joined end to end with random turns in the plane: L, V, U, Z and zigzag shapes."""
    thickness = rng.uniform(0.012, 0.045)
    heading, point, parts = 0.0, np.zeros(3), []
    for i in range(int(rng.integers(2, 5))):
        if i:
            heading += rng.choice([-1, 1]) * rng.uniform(np.radians(40), np.radians(140))
        end = point + rng.uniform(0.03, 0.16) * np.array([np.cos(heading), np.sin(heading), 0.0])
        parts.append(_bar(rng, point, end, thickness, colour()))
        point = end
    return parts


def _branch(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A main bar with 1-3 cross bars: T, +, F and comb shapes."""
    length, thickness = rng.uniform(0.06, 0.30), rng.uniform(0.012, MAX_BAR)
    parts = [_bar(rng, np.array([-length / 2, 0, 0]), np.array([length / 2, 0, 0]), thickness, colour())]
    for _ in range(int(rng.integers(1, 4))):
        x = rng.uniform(-0.5, 0.5) * length
        reach = rng.uniform(0.02, 0.12)
        low = -reach if rng.uniform() < 0.4 else 0.0  # through the main bar (a cross) or out of one side
        parts.append(_bar(rng, np.array([x, low, 0]), np.array([x, reach, 0]), rng.uniform(0.012, MAX_BAR),
                          colour()))
    return parts


def _dumbbell(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A thin handle with a knob on one or both ends: dumbbells, mallets, hammer-like objects."""
    length, radius = rng.uniform(0.05, 0.26), rng.uniform(0.006, 0.02)
    kind = "capsule" if rng.uniform() < 0.5 else "cylinder"
    parts = [rod((-length / 2, 0, 0), (length / 2, 0, 0), radius, kind=kind, **colour())]
    for x in ([length / 2] if rng.uniform() < 0.4 else [-length / 2, length / 2]):
        parts.append(_knob(rng, np.array([x, 0.0, 0.0]), colour()))
    return parts


def _knob(rng: np.random.Generator, center: np.ndarray, style: dict) -> GeomPart:
    """A sphere, box, ellipsoid or cylinder at most MAX_KNOB across, or a head bar across the handle (a hammer's)."""
    half = rng.uniform(0.012, MAX_KNOB / 2, 3)
    choice = rng.integers(5)
    if choice == 4:
        across = (rng.uniform(0.006, MAX_BAR / 2), rng.uniform(0.03, 0.08), rng.uniform(0.006, MAX_BAR / 2))
        return GeomPart(kind="box", size=across, pos=tuple(center), **style)
    if choice == 0:
        return ball(center, half[0], **style)
    if choice == 1:
        return GeomPart(kind="box", size=tuple(half), pos=tuple(center), quat=yaw_quat(rng.uniform(0, np.pi)), **style)
    if choice == 2:
        return GeomPart(kind="ellipsoid", size=tuple(half), pos=tuple(center), **style)
    axis = np.eye(3)[rng.integers(3)]
    return rod(center - axis * half[1], center + axis * half[1], half[0], kind="cylinder", **style)


def _cluster(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """2-4 overlapping blobs in a row, each turned its own way, all standing on one floor: lumpy objects.

    Blobs turn by a random yaw after lying on a random side (not at any angle), and their bottoms are
    level, so the object rests as drawn instead of tumbling for seconds after a drop.
    """
    parts, x, previous = [], 0.0, 0.0
    for i in range(int(rng.integers(2, 5))):
        half = rng.uniform(0.008, MAX_KNOB / 2, 3)
        kind = ("box", "sphere", "ellipsoid", "capsule", "cylinder")[rng.integers(5)]
        size = (half[0], 0.0, 0.0) if kind == "sphere" else tuple(half)
        reach = float(half[0] + half[1]) if kind == "capsule" else float(np.max(half))
        x += 0.0 if i == 0 else 0.7 * (previous + reach)
        quat = _quat_mul(yaw_quat(rng.uniform(0, 2 * np.pi)), _SIDES[rng.integers(len(_SIDES))])
        part = GeomPart(kind=kind, size=size, pos=(x, rng.uniform(-0.01, 0.01), 0.0), quat=quat, **colour())
        parts.append(part.moved(np.array([0.0, 0.0, part.support(np.array([0.0, 0.0, -1.0]))])))
        previous = reach
    return parts


def _flat(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """1-3 flat convex plates 5-15 mm thick, end to end: blades, scrapers, spatulas, rulers."""
    from scipy.spatial import ConvexHull

    parts, x = [], 0.0
    count = int(rng.integers(1, 4))
    for _ in range(count):
        length = rng.uniform(0.04, 0.20 if count == 1 else 0.12)
        width, thickness = rng.uniform(0.015, MAX_KNOB), rng.uniform(0.005, 0.015)
        angles = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(4, 11))))
        radii = rng.uniform(0.75, 1.0, len(angles))
        outline = np.c_[np.cos(angles) * radii * length / 2, np.sin(angles) * radii * width / 2]
        outline = outline[ConvexHull(outline).vertices] + (x + length / 2, rng.uniform(-0.01, 0.01))
        parts.append(plate(outline, 0.0, thickness, **colour()))
        x += 0.85 * length
    return parts


def _bladed(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A compact body with one or two thin parts out of it: knives, chisels, awls, spatulas, shears.

    The thin part (a tapered plate 3-6 mm thick, 3-20 mm wide at the root) is what shows the object's
    axis; the body (a plate, a block or a lying handle) holds most of the mass. Revision 2 only.
    """
    from scipy.spatial import ConvexHull

    body_length, body_width = rng.uniform(0.03, 0.12), rng.uniform(0.02, MAX_KNOB)
    body_height = rng.uniform(0.006, 0.03)
    kind = rng.integers(3)
    if kind == 0:
        angles = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(5, 11))))
        outline = np.c_[np.cos(angles) * body_length / 2, np.sin(angles) * body_width / 2]
        body = plate(outline[ConvexHull(outline).vertices], 0.0, body_height, **colour())
    elif kind == 1:
        body = block((0.0, 0.0, body_height / 2), (body_length, body_width, body_height), **colour())
    else:
        radius = min(body_width, 0.04) / 2
        body = rod((-body_length / 2, 0, radius), (body_length / 2, 0, radius), radius, kind="cylinder", **colour())
    parts, style = [body], colour()
    sides = [1.0] if rng.uniform() < 0.7 else [1.0, -1.0]
    for side in sides:
        length = rng.uniform(0.04, 0.16 if len(sides) == 1 else 0.09)  # within 30 cm: no scaling thins a blade
        root = rng.uniform(0.003, 0.02)
        tip = root * rng.uniform(0.15, 1.0)
        thickness = rng.uniform(0.003, 0.006)
        turn = rng.uniform(-0.35, 0.35)  # the thin part need not be in line with the body
        direction = side * np.array([np.cos(turn), np.sin(turn)])
        normal = np.array([-direction[1], direction[0]])
        origin = np.array([side * body_length / 2 * 0.9, rng.uniform(-0.3, 0.3) * body_width])
        outline = [origin + normal * root / 2, origin - normal * root / 2,
                   origin + direction * length - normal * tip / 2, origin + direction * length + normal * tip / 2]
        parts.append(plate(outline, 0.0, thickness, **style))
    return parts


def _offset_blade(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A thin flat blade with a handle on a cranked shank: trowels, offset scrapers and spatulas. Revision 3.

    The blade (2-4 mm) lies on the floor and may be wider than the jaw; the handle rises from the shank
    above the blade's plane and slopes down to rest its far end on the floor, as a trowel lies on a table.
    """
    from scipy.spatial import ConvexHull

    length, width = rng.uniform(0.05, 0.15), rng.uniform(0.03, 0.12)
    thickness = rng.uniform(0.002, 0.004)
    taper = rng.uniform(0.3, 1.0)  # 1: a rectangle, lower: towards a triangle (the tip narrower than the heel)
    corners = np.array([(0.0, width / 2), (length, taper * width / 2), (length, -taper * width / 2),
                        (0.0, -width / 2)])
    corners += rng.uniform(-0.004, 0.004, corners.shape)
    blade = plate(corners[ConvexHull(corners).vertices], 0.0, thickness, **colour())
    radius = rng.uniform(0.009, 0.018)
    rise = rng.uniform(0.01, 0.045)  # how far the handle's root sits above the blade's plane
    handle_length = rng.uniform(0.07, min(0.13, 0.25 - length))  # within 30 cm: no scaling thins the blade
    heel = np.array([rng.uniform(0.0, 0.3) * length, rng.uniform(-0.2, 0.2) * width, thickness])
    turn = rng.uniform(-0.3, 0.3)  # the handle need not point along the blade
    back = np.array([-np.cos(turn), np.sin(turn), 0.0])
    root = heel + back * rng.uniform(0.015, 0.04) + np.array([0.0, 0.0, rise + radius - thickness])
    end = root + back * handle_length
    end[2] = radius  # the far end rests on the floor
    shank_radius = rng.uniform(0.003, 0.006)
    shank = rod(heel + np.array([0.0, 0.0, shank_radius - thickness]), root, shank_radius, **colour())
    handle = rod(root, end, radius, kind="capsule" if rng.uniform() < 0.5 else "cylinder", **colour())
    return [blade, shank, handle]


def _cranked(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A long bar with a crank (a short diagonal step to a parallel end) and sometimes a bent claw at the far
    end: pry bars, goosenecks, offset wrenches, cat's paws. The bars are flat (thin and up to 45 mm wide) or
    round. Revision 3."""
    flat = rng.uniform() < 0.5
    if flat:
        thickness, width = rng.uniform(0.004, 0.012), rng.uniform(0.012, 0.045)
    else:
        thickness = width = rng.uniform(0.01, 0.03)

    def segment(start: np.ndarray, end: np.ndarray, style: dict) -> GeomPart:
        if not flat:
            return rod(start + (0, 0, thickness / 2), end + (0, 0, thickness / 2), thickness / 2,
                       kind="cylinder" if rng.uniform() < 0.5 else "capsule", **style)
        direction = (end - start) / np.linalg.norm(end - start)
        a, b = start - direction * width / 2 * 0.6, end + direction * width / 2 * 0.6  # joints overlap
        return block((a + b) / 2 + (0, 0, thickness / 2), (np.linalg.norm(b - a), width, thickness),
                     yaw=float(np.arctan2(direction[1], direction[0])), **style)

    style = colour()
    main = rng.uniform(0.10, 0.24)
    step = rng.uniform(0.015, 0.05) * rng.choice([-1, 1])
    step_length = rng.uniform(0.02, 0.05)
    points = [np.array([0.0, 0.0, 0.0]), np.array([main, 0.0, 0.0]), np.array([main + step_length, step, 0.0]),
              np.array([main + step_length + rng.uniform(0.02, 0.06), step, 0.0])]
    parts = [segment(points[i], points[i + 1], style) for i in range(3)]
    if rng.uniform() < 0.5:  # a claw bent back at the far end
        bend = rng.choice([-1, 1]) * rng.uniform(np.radians(50), np.radians(120))
        claw = points[3] + rng.uniform(0.02, 0.05) * np.array([np.cos(bend), np.sin(bend) * np.sign(step), 0.0])
        parts.append(segment(points[3], claw, style))
    return parts


def _long_flat(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A long flat body 18-30 cm: levels, rules, straightedges, floats and files, sometimes with a grip or a
    raised block on it (a level's vial). Lying on a face, 2-60 mm tall, 12-70 mm wide. Revision 3."""
    length = rng.uniform(0.18, SIZE_RANGE[1])
    width = rng.uniform(0.012, MAX_KNOB)
    height = rng.uniform(0.002, 0.012) if rng.uniform() < 0.4 else rng.uniform(0.012, 0.06)
    parts = [block((0.0, 0.0, height / 2), (length, width, height), **colour())]
    extras = int(rng.integers(0, 3))
    for _ in range(extras):
        if rng.uniform() < 0.5:  # a grip along part of it, as wide as the body or narrower
            grip_length = rng.uniform(0.05, 0.12)
            x = rng.uniform(-0.5, 0.5) * (length - grip_length)
            grip_height = rng.uniform(0.008, 0.03)
            parts.append(block((x, 0.0, height + grip_height / 2 - 0.001),
                               (grip_length, width * rng.uniform(0.5, 1.0), grip_height), **colour()))
        else:  # a block on or through it: a vial housing, an end cap
            size = rng.uniform(0.01, 0.04, 3) * (1.0, 1.0, 0.6)
            x = rng.uniform(-0.5, 0.5) * length
            parts.append(block((x, 0.0, min(size[2], height) / 2 + height / 2),
                               (size[0], min(width, size[1]) + 0.002, max(size[2], height)), **colour()))
    return parts


def _frame(rng: np.random.Generator, colour: _Materials) -> list[GeomPart]:
    """A hollow frame of 3-4 bars around an empty middle, or 3 bars open on one side (a U): saw frames,
    squares, guards and brackets. The bars are boxes 5-25 mm thick, the frame 8-28 cm across. Revision 3."""
    sides = int(rng.integers(3, 5))
    span, depth = rng.uniform(0.08, 0.28), rng.uniform(0.05, 0.16)
    if sides == 3 and rng.uniform() < 0.6:  # a triangle (a square's body)
        corners = np.array([(0.0, 0.0), (span, 0.0), (rng.uniform(0.0, 0.3) * span, depth)])
        closed = True
    else:  # a rectangle or trapezoid, closed or open on one side
        inset = rng.uniform(0.0, 0.25) * span
        corners = np.array([(0.0, 0.0), (span, 0.0), (span - inset, depth), (inset, depth)])
        closed = sides == 4 or rng.uniform() < 0.3
    height = rng.uniform(0.005, 0.025)
    parts = []
    count = len(corners) if closed else len(corners) - 1
    for i in range(count):
        a, b = corners[i], corners[(i + 1) % len(corners)]
        thickness = rng.uniform(0.006, 0.025)
        direction = (b - a) / np.linalg.norm(b - a)
        a, b = a - direction * thickness / 2, b + direction * thickness / 2
        parts.append(block((*((a + b) / 2), height / 2), (np.linalg.norm(b - a), thickness, height),
                           yaw=float(np.arctan2(direction[1], direction[0])), **colour()))
    return parts[:4]


_SIDES = ((1.0, 0.0, 0.0, 0.0), (np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0), (np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0))


def _quat_mul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    """Hamilton product a·b (wxyz): rotate by b, then by a."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


# Family shares: hulls are the most varied, so they get the largest share.
FAMILIES: dict[str, float] = {"hull": 0.3, "chain": 0.2, "branch": 0.15, "dumbbell": 0.15, "cluster": 0.1,
                              "flat": 0.1}
BLADED_SHARE = 0.15  # revision 2: bladed objects, the other families scaled down to make room
# Revision 3: revision 1 and four shapes its families barely draw (no bladed objects: revision 2's lowered
# the scissors), the others scaled down to make room.
SHAPE_SHARES: dict[str, float] = {"offset_blade": 0.09, "cranked": 0.09, "long_flat": 0.09, "frame": 0.09}
REVISIONS = (1, 2, 3)
BUILDERS: dict[str, Callable[[np.random.Generator, _Materials], list[GeomPart]]] = {
    "hull": _hull, "chain": _chain, "branch": _branch, "dumbbell": _dumbbell, "cluster": _cluster,
    "flat": _flat, "bladed": _bladed, "offset_blade": _offset_blade, "cranked": _cranked, "long_flat": _long_flat,
    "frame": _frame,
}


def family_shares(revision: int) -> dict[str, float]:
    """Each family's share of the objects. Revision 1 is the family every result before bladed objects used;
    revision 2 adds thin blades on compact bodies (the parts of revision 1 are all at least 5 mm thick and
    12 mm wide, so a student never had to read an axis from a line 1-2 px wide); revision 3 adds offset blades,
    cranked bars, long flat bodies and hollow frames to revision 1."""
    if revision == 1:
        return FAMILIES
    if revision == 2:
        return {**{name: share * (1.0 - BLADED_SHARE) for name, share in FAMILIES.items()}, "bladed": BLADED_SHARE}
    if revision == 3:
        rest = 1.0 - sum(SHAPE_SHARES.values())
        return {**{name: share * rest for name, share in FAMILIES.items()}, **SHAPE_SHARES}
    raise ValueError(f"unknown random family revision {revision}; valid: {', '.join(map(str, REVISIONS))}")
