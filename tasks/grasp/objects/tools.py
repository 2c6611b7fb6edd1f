"""The 18 construction tools of the paper's Table 1, in six shape categories, at real sizes and masses.

Each tool is drawn lying as it would on a tray floor (z up), then centred on its bounding box. Sizes and
masses come from common catalogue items (named per tool); ``relative_density`` puts the mass where it
really is (a steel head on a fibreglass handle, a drill's motor and battery), which decides where a
grasp balances. The pad closes at most 88 mm and pulls 20 N with friction 1, so holding needs
m·g < 2·μ·F ≈ 40 N: the heaviest tool (1.8 kg hammer drill, 17.7 N) keeps a margin of about 2x.
Interiors are solid (a pipe is a solid cylinder, scissor loops are filled plates): a top-down grasp
only meets the outside. Hollow tubes and loops would need many convex pieces for nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from skillforge.tasks.grasp.objects.model import GeomPart, ObjectModel, centered
from skillforge.tasks.grasp.objects.parts import block, disc, faceted_rod, oval, plate, rod

# Materials: colour and density (kg/m³; only ratios within a tool matter).
STEEL = {"rgba": (0.62, 0.64, 0.68, 1.0), "relative_density": 7850.0}
DARK_STEEL = {"rgba": (0.25, 0.26, 0.28, 1.0), "relative_density": 7850.0}
ALUMINIUM = {"rgba": (0.78, 0.79, 0.82, 1.0), "relative_density": 2700.0}
RUBBER_GRIP = {"rgba": (0.12, 0.12, 0.13, 1.0), "relative_density": 1100.0}
RED_GRIP = {"rgba": (0.75, 0.12, 0.1, 1.0), "relative_density": 1200.0}
WOOD = {"rgba": (0.72, 0.55, 0.33, 1.0), "relative_density": 650.0}
YELLOW_PLASTIC = {"rgba": (0.95, 0.75, 0.1, 1.0), "relative_density": 700.0}
BLUE_PLASTIC = {"rgba": (0.1, 0.35, 0.75, 1.0), "relative_density": 700.0}

TEST_TOOLS = ("hammer", "pipe", "scissors", "clamp", "rebar", "cordless_drill")  # one per category, as in the paper
CATEGORIES: dict[str, tuple[str, ...]] = {
    "rod": ("hammer", "wrench", "crowbar"),
    "cylindrical": ("flashlight", "paint_roller", "pipe"),
    "flat": ("brush", "scraper", "scissors"),
    "clamp": ("clamp", "pliers", "needle_nose_pliers"),
    "slender": ("scaffolding_pin", "rebar", "screwdriver"),
    "drill": ("cordless_drill", "hammer_drill", "impact_driver"),
}
ALL_TOOLS = tuple(name for names in CATEGORIES.values() for name in names)
TRAIN_TOOLS = tuple(name for name in ALL_TOOLS if name not in TEST_TOOLS)
# Six more tools, in neither Table 1 nor training: for choosing between trained policies. They sit in the two
# categories whose test tools decide the test mean (thin blades and loops; jawed tools held between diverging
# handles), which the 12 training-category tools above barely measure. None has the test clamp's bar between wide
# arms: the C-clamp and bar clamp drawn for that were lifted by the scripted expert in 0-4 of 10 tries.
SELECTION_CATEGORIES: dict[str, tuple[str, ...]] = {
    "flat": ("tin_snips", "taping_knife", "electrician_scissors"),
    "clamp": ("spring_clamp", "locking_pliers", "groove_joint_pliers"),
}
SELECTION_TOOLS = tuple(name for names in SELECTION_CATEGORIES.values() for name in names)


def tool(name: str) -> ObjectModel:
    """Build one tool by name (see ``ALL_TOOLS`` and ``SELECTION_TOOLS``)."""
    return build_tool(name, _DRAWINGS, CATEGORIES, SELECTION_CATEGORIES)


def build_tool(name: str, drawings: Mapping[str, Callable[[], Drawing]],
               *categories: Mapping[str, tuple[str, ...]]) -> ObjectModel:
    """Tool ``name`` from its drawing, in the category of the first table listing it: how every tool set builds."""
    parts, mass, friction, description = drawings[name]()
    category = next(c for table in categories for c, names in table.items() if name in names)
    return ObjectModel(name=name, category=category, parts=centered(parts), mass=mass,
                       friction=(friction, 0.005, 0.0001), description=description)


Drawing = tuple[list[GeomPart], float, float, str]  # parts, mass (kg), sliding friction, where the numbers come from


def _hammer() -> Drawing:
    head = [block((0.150, 0, 0), (0.032, 0.036, 0.029), **STEEL),  # the eye, around the handle
            rod((0.150, 0.018, 0), (0.150, 0.057, 0), 0.0145, kind="cylinder", **STEEL),  # neck and Ø29 face
            block((0.150, -0.048, 0), (0.024, 0.060, 0.016), **STEEL)]  # the claw
    handle = block((-0.0125, 0, 0), (0.305, 0.032, 0.025), **RUBBER_GRIP)
    return [handle, *head], 0.62, 0.8, "16 oz fibreglass claw hammer: 0.33 m, head 0.135 m, 0.62 kg (0.45 kg head)"


def _wrench() -> Drawing:
    parts = [block((0, 0, 0.0035), (0.16, 0.020, 0.007), **STEEL),
             block((0.095, 0, 0.004), (0.040, 0.044, 0.008), yaw=0.26, **STEEL),  # open end, slot not cut
             disc((-0.100, 0, 0.005), 0.0165, 0.010, **STEEL)]  # ring end
    return parts, 0.21, 0.6, "19 mm combination spanner, lying flat: 0.24 m, 20 mm shank, 0.21 kg"


def _crowbar() -> Drawing:
    parts = [rod((-0.14, 0, 0), (0.10, 0, 0), 0.008, **DARK_STEEL),
             rod((0.10, 0, 0), (0.135, 0.03, 0), 0.008, **DARK_STEEL),  # gooseneck
             rod((0.135, 0.03, 0), (0.125, 0.07, 0), 0.008, **DARK_STEEL),  # nail claw
             block((-0.150, 0, 0), (0.030, 0.018, 0.008), **DARK_STEEL)]  # chisel end
    return parts, 0.50, 0.6, "12 in wrecking bar, 16 mm (5/8 in) hex steel: 0.31 m, 0.5 kg"


def _flashlight() -> Drawing:
    body = {**ALUMINIUM, "relative_density": 2300.0}  # two D cells inside the barrel
    parts = [rod((-0.125, 0, 0), (0.06, 0, 0), 0.020, kind="cylinder", **body),
             faceted_rod((0.06, 0, 0), (0.09, 0, 0), 0.020, end_radius=0.0275, sides=16, **body),
             rod((0.09, 0, 0), (0.125, 0, 0), 0.0275, kind="cylinder", **{**ALUMINIUM, "relative_density": 1200.0})]
    return parts, 0.60, 0.6, "2 D-cell aluminium flashlight: 0.25 m, barrel Ø40 mm, head Ø55 mm, 0.6 kg with cells"


def _paint_roller() -> Drawing:
    cover = {"rgba": (0.95, 0.93, 0.85, 1.0), "relative_density": 220.0}  # hollow core and nap
    parts = [rod((0, -0.09, 0), (0, 0.09, 0), 0.0275, kind="cylinder", **cover),
             rod((0, 0.09, 0), (0, 0.11, 0), 0.003, **STEEL),  # the frame wire
             rod((0, 0.11, 0), (0.115, 0.11, 0), 0.003, **STEEL),
             rod((0.11, 0.11, 0), (0.24, 0.11, 0), 0.016, kind="cylinder", **{**RED_GRIP, "relative_density": 900.0})]
    return parts, 0.33, 0.9, ("7 in roller frame with 1/4 in nap cover: cover 0.18 m x Ø55 mm, handle Ø32 mm, "
                              "0.27 x 0.22 m, 0.33 kg")


def _pipe() -> Drawing:
    parts = [rod((-0.175, 0, 0), (0.175, 0, 0), 0.0211, kind="cylinder", **ALUMINIUM)]
    return parts, 0.32, 0.6, ("1-1/4 in NPS aluminium pipe, OD 42.2 mm, sched. 10: 0.35 m section (fits the 0.40 m "
                              "tray), 0.93 kg/m -> 0.32 kg")


def _brush() -> Drawing:
    parts = [block((0.0875, 0, 0.007), (0.055, 0.050, 0.014), rgba=(0.2, 0.15, 0.1, 1.0), relative_density=300.0),
             block((0.0425, 0, 0.009), (0.035, 0.054, 0.018), **{**STEEL, "relative_density": 1500.0}),  # ferrule
             plate(oval((-0.04, 0), 0.15, 0.026, sides=16), 0.0, 0.012, **WOOD)]
    return parts, 0.09, 0.7, "2 in (50 mm) paint brush, lying flat: 0.23 m, handle 26 x 12 mm, 0.09 kg"


def _scraper() -> Drawing:
    parts = [block((0.055, 0, 0.001), (0.090, 0.051, 0.002), **STEEL),  # 1 mm blade drawn 2 mm: thin boxes tunnel
             plate(oval((-0.045, 0), 0.12, 0.030, sides=16), 0.0, 0.022, **{**BLUE_PLASTIC, "relative_density": 900.0})]
    return parts, 0.10, 0.7, "2 in stiff putty knife / scraper: 0.205 m, blade 51 mm, handle 30 x 22 mm, 0.10 kg"


def _scissors() -> Drawing:
    handle = {**BLUE_PLASTIC, "relative_density": 2500.0}  # filled loops stand for the ring plastic
    parts = [plate([(0, 0.009), (0.095, 0.0015), (0.095, -0.0015), (0, -0.009)], 0.0, 0.004, **STEEL),  # closed blades
             block((-0.025, 0.008, 0.0045), (0.05, 0.010, 0.009), **handle),
             block((-0.025, -0.008, 0.0045), (0.05, 0.010, 0.009), **handle),
             plate(oval((-0.075, 0.016), 0.050, 0.028), 0.0, 0.009, **handle),  # thumb loop
             plate(oval((-0.075, -0.018), 0.060, 0.030), 0.0, 0.009, **handle)]  # finger loop
    return parts, 0.10, 0.6, "8 in office/utility scissors, closed, lying flat: 0.20 m, 63 mm across the loops, 0.10 kg"


def _clamp() -> Drawing:
    cast = {**DARK_STEEL, "relative_density": 4000.0}  # ribbed cast arms
    parts = [block((0, 0, 0), (0.22, 0.017, 0.006), **STEEL),  # the bar
             block((0.10, 0.034, 0), (0.020, 0.085, 0.018), **cast),  # fixed arm
             block((-0.02, 0.031, 0), (0.022, 0.080, 0.018), **cast),  # sliding arm, opened 100 mm
             rod((-0.04, 0.06, 0), (0.02, 0.06, 0), 0.005, **STEEL),  # screw
             rod((-0.031, 0.06, 0), (-0.131, 0.06, 0), 0.015, kind="cylinder", **WOOD)]  # handle
    return parts, 0.55, 0.6, "F-clamp 150 x 60 mm (bar 0.22 m x 17 x 6 mm): 0.24 m overall, 0.55 kg"


def _pliers(jaw_length: float, jaw_root: float, jaw_tip: float, thickness: float, pivot: float,
            handle_end: tuple[float, float], grip_radius: float) -> list[GeomPart]:
    """Closed pliers lying flat: a tapered jaw, a pivot disc and two diverging gripped handles."""
    h = thickness / 2
    parts = [plate([(0, jaw_root), (jaw_length, jaw_tip), (jaw_length, -jaw_tip), (0, -jaw_root)], 0.0, thickness,
                   **STEEL),
             disc((0, 0, h), pivot, thickness, **STEEL)]
    for side in (1, -1):
        parts.append(rod((-0.01, side * 0.007, grip_radius), (handle_end[0], side * handle_end[1], grip_radius),
                         grip_radius, **{**RED_GRIP, "relative_density": 3000.0}))  # steel core in a PVC grip
    return parts


def _combination_pliers() -> Drawing:
    parts = _pliers(0.055, 0.013, 0.008, 0.012, 0.015, (-0.145, 0.028), 0.008)
    return parts, 0.30, 0.9, "8 in (200 mm) combination pliers, lying flat: 72 mm across the handles, 0.30 kg"


def _needle_nose_pliers() -> Drawing:
    parts = _pliers(0.075, 0.009, 0.002, 0.010, 0.011, (-0.125, 0.024), 0.007)
    return parts, 0.18, 0.9, "8 in (200 mm) long-nose pliers, lying flat: 0.21 m, 62 mm across the handles, 0.18 kg"


def _scaffolding_pin() -> Drawing:
    parts = [rod((-0.075, 0, 0), (0.075, 0, 0), 0.00635, **STEEL),
             rod((-0.075, 0, 0), (-0.075, 0.05, 0), 0.00635, **STEEL)]  # the bent handle
    return parts, 0.20, 0.6, "L-shaped scaffold frame lock pin, Ø12.7 mm steel: 0.16 m shaft, 0.05 m leg, 0.20 kg"


def _rebar() -> Drawing:
    rusty = {**DARK_STEEL, "rgba": (0.45, 0.3, 0.2, 1.0)}
    parts = [rod((-0.175, 0, 0), (0.175, 0, 0), 0.00635, kind="cylinder", **rusty)]
    return parts, 0.35, 0.7, "#4 rebar (Ø12.7 mm, 0.994 kg/m), 0.35 m cut: 0.35 kg"


def _screwdriver() -> Drawing:
    parts = [faceted_rod((-0.10, 0, 0), (0.0, 0, 0), 0.016, sides=6, **{**RED_GRIP, "relative_density": 1200.0}),
             rod((0.0, 0, 0), (0.10, 0, 0), 0.003, **STEEL)]
    return parts, 0.10, 0.8, "PH2 x 100 mm screwdriver: 0.20 m, hexagonal handle 28 mm across flats, 0.10 kg"


def _pistol_drill(motor: tuple[float, float, float], nose: list[tuple[float, float, float]], handle_size: tuple,
                  body: dict) -> list[GeomPart]:
    """A pistol-grip power tool lying on its side: x forward, y from grip to motor, z its flank (up).

    ``motor`` is (rear x, front x, radius) on the line y = motor axis height; ``nose`` continues it
    forwards as (front x, radius, density) steps; the grip hangs below the motor's rear half.
    """
    rear, front, radius = motor
    axis_y = handle_size[1] / 2 + 0.01
    parts = [rod((rear, axis_y, 0), (front, axis_y, 0), radius, kind="cylinder", **body)]
    x = front
    for end, r, density in nose:
        parts.append(rod((x, axis_y, 0), (end, axis_y, 0), r, kind="cylinder",
                         **{**DARK_STEEL, "relative_density": density}))
        x = end
    grip_x = rear + handle_size[0] / 2 + 0.03
    parts.append(block((grip_x, 0, 0), handle_size, **{**RUBBER_GRIP, "relative_density": 700.0}))
    return parts


def _cordless_drill() -> Drawing:
    body = {**YELLOW_PLASTIC, "relative_density": 1200.0}  # motor and gearbox
    parts = _pistol_drill((-0.08, 0.065, 0.030), [(0.12, 0.021, 2600.0)], (0.046, 0.13, 0.036), body)
    parts.append(block((-0.02, -0.09, 0), (0.11, 0.07, 0.078), **{**RUBBER_GRIP, "relative_density": 700.0}))
    return parts, 1.30, 0.9, ("18 V compact drill/driver with 1.5 Ah pack, on its side: 0.20 m long, 0.23 m tall, "
                              "78 mm wide, 1.3 kg")


def _hammer_drill() -> Drawing:
    body = {**BLUE_PLASTIC, "relative_density": 2200.0}
    parts = _pistol_drill((-0.12, 0.08, 0.0325), [(0.12, 0.025, 3000.0), (0.175, 0.021, 2600.0)],
                          (0.048, 0.14, 0.038), body)
    parts.append(rod((-0.066, -0.07, 0), (-0.11, -0.10, 0), 0.009, **RUBBER_GRIP))  # cord strain relief
    return parts, 1.80, 0.9, ("corded 13 mm hammer drill (side handle off), on its side: 0.30 m long, 0.22 m tall, "
                              "Ø65 mm motor, 1.8 kg")


def _impact_driver() -> Drawing:
    body = {**YELLOW_PLASTIC, "relative_density": 1800.0}
    parts = _pistol_drill((-0.07, 0.045, 0.027), [(0.07, 0.019, 3000.0)], (0.042, 0.12, 0.034), body)
    parts.append(block((-0.025, -0.085, 0), (0.10, 0.06, 0.075), **{**RUBBER_GRIP, "relative_density": 900.0}))
    return parts, 1.30, 0.9, "18 V 1/4 in impact driver with 2 Ah pack, on its side: 0.145 m long, 0.21 m tall, 1.3 kg"


def _tin_snips() -> Drawing:
    parts = _pliers(0.065, 0.014, 0.004, 0.008, 0.016, (-0.175, 0.032), 0.009)  # short blades, long levers
    parts.append(disc((-0.02, 0, 0.004), 0.011, 0.008, **STEEL))  # the compound link behind the pivot
    return parts, 0.45, 0.8, "10 in straight-cut aviation snips, closed, lying flat: 0.25 m, 0.45 kg"


def _taping_knife() -> Drawing:
    parts = [plate([(0.0, 0.025), (0.10, 0.076), (0.10, -0.076), (0.0, -0.025)], 0.0, 0.002, **STEEL),  # 152 mm edge
             block((-0.012, 0, 0.006), (0.024, 0.030, 0.012), **STEEL),  # ferrule
             plate(oval((-0.080, 0), 0.13, 0.032, sides=16), 0.0, 0.022, **{**BLUE_PLASTIC, "relative_density": 900.0})]
    return parts, 0.20, 0.7, "6 in drywall taping knife: blade 152 mm wide, 0.25 m overall, handle 32 x 22 mm, 0.20 kg"


def _electrician_scissors() -> Drawing:
    handle = {**YELLOW_PLASTIC, "relative_density": 2500.0}  # filled loops stand for the ring plastic
    parts = [plate([(0, 0.012), (0.055, 0.004), (0.055, -0.004), (0, -0.012)], 0.0, 0.005, **STEEL),  # short blades
             disc((0, 0, 0.005), 0.010, 0.010, **STEEL),  # the pivot boss, as thick as the loops
             block((-0.014, 0.008, 0.005), (0.028, 0.012, 0.010), **handle),  # the shanks into the loops
             block((-0.014, -0.008, 0.005), (0.028, 0.012, 0.010), **handle),
             plate(oval((-0.045, 0.015), 0.055, 0.026), 0.0, 0.010, **handle),
             plate(oval((-0.045, -0.015), 0.055, 0.026), 0.0, 0.010, **handle)]
    return parts, 0.09, 0.6, "5.5 in electrician's scissors, closed, lying flat: 0.13 m, 56 mm across the loops, 0.09 kg"


def _spring_clamp() -> Drawing:
    nylon = {**RED_GRIP, "relative_density": 1150.0}
    parts = [block((0.045, 0, 0.011), (0.07, 0.030, 0.022), **nylon),  # closed jaws with their pads
             disc((0.005, 0, 0.011), 0.014, 0.022, **DARK_STEEL),  # the spring coil, seen end on
             rod((0.0, 0.010, 0.009), (-0.105, 0.034, 0.009), 0.009, **nylon),
             rod((0.0, -0.010, 0.009), (-0.105, -0.034, 0.009), 0.009, **nylon)]
    return parts, 0.12, 0.8, "4 in (100 mm opening) nylon spring clamp, closed, on its side: 0.16 m, 0.12 kg"


def _locking_pliers() -> Drawing:
    parts = _pliers(0.045, 0.016, 0.010, 0.014, 0.014, (-0.15, 0.022), 0.0075)
    parts.append(rod((-0.15, 0.022, 0.0075), (-0.20, 0.022, 0.0075), 0.0055, **STEEL))  # adjusting screw
    parts.append(disc((-0.205, 0.022, 0.0075), 0.0075, 0.015, **STEEL))  # its knurled knob
    return parts, 0.50, 0.8, "10 in curved-jaw locking pliers, locked, lying flat: 0.25 m with the screw, 0.50 kg"


def _groove_joint_pliers() -> Drawing:
    parts = _pliers(0.050, 0.022, 0.015, 0.012, 0.019, (-0.20, 0.030), 0.0085)  # wide jaws, long handles
    return parts, 0.33, 0.9, "10 in tongue-and-groove (water pump) pliers, closed, lying flat: 0.25 m, 0.33 kg"


_DRAWINGS: dict[str, Callable[[], Drawing]] = {
    "hammer": _hammer, "wrench": _wrench, "crowbar": _crowbar,
    "flashlight": _flashlight, "paint_roller": _paint_roller, "pipe": _pipe,
    "brush": _brush, "scraper": _scraper, "scissors": _scissors,
    "clamp": _clamp, "pliers": _combination_pliers, "needle_nose_pliers": _needle_nose_pliers,
    "scaffolding_pin": _scaffolding_pin, "rebar": _rebar, "screwdriver": _screwdriver,
    "cordless_drill": _cordless_drill, "hammer_drill": _hammer_drill, "impact_driver": _impact_driver,
    "tin_snips": _tin_snips, "taping_knife": _taping_knife, "electrician_scissors": _electrician_scissors,
    "spring_clamp": _spring_clamp, "locking_pliers": _locking_pliers, "groove_joint_pliers": _groove_joint_pliers,
}
