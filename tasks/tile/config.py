"""The tile task's config, in groups: grid, tile, stand, context, views, suction, success, actions.

Heights are in the world frame, whose origin is the robot's base on the lift platform's deck: the
platform has lifted the arm to the ceiling, the floor is far below.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from skillforge.env import TaskConfig
from skillforge.fields import setting


@dataclass(kw_only=True)
class GridConfig:
    """A suspended ceiling: T-bars (main runners along x, cross tees along y) and the tiles already in."""

    pitch: float = setting(0.61, "distance between T-bar centre lines (m): a 0.61 m cell")
    flange_width: float = setting(0.024, "width of a T-bar's flange, the ledge tiles rest on (m)")
    flange_thickness: float = setting(0.004, "flange thickness (m)")
    web_height: float = setting(0.038, "height of the T-bar's upright web above the flange (m)")
    web_thickness: float = setting(0.006, "web thickness (m)")
    height: float = setting(1.12, "height of the flanges' top above the robot's base (m): the lift has raised the arm "
                                  "to where it holds a tile up comfortably")
    cells: tuple[int, int] = setting((4, 4), "cells along x and y")
    plenum: float = setting(0.50, "height of the dark structural slab above the flanges (m)")
    open_beyond: bool = setting(False, "leave the three cells beyond the target along the tile's way in empty too (the "
                                       "row and column past it not installed yet, as when a ceiling is tiled in "
                                       "order): the tile is then levelled and squared where the cameras below see "
                                       "it; by default every neighbour holds a tile and hides that part of the way. "
                                       "The translation judge finds the target by its one empty cell, so it cannot "
                                       "grade translators in this grid")


@dataclass(kw_only=True)
class TileConfig:
    size: float = setting(0.60, "tile side (m): wider than the opening between the flanges, so it goes in tilted", above=0)
    thickness: float = setting(0.016, "tile thickness (m)", above=0)
    mass: float = setting(1.2, "tile mass (kg)", above=0)


@dataclass(kw_only=True)
class StandConfig:
    """The tile's start: flat on a cart whose top is an open frame, so the tool comes from underneath."""

    center: tuple[float, float] = setting((0.046, -0.648), "the stand's centre (m, world xy)")
    yaw: float = setting(-1.5, "the stand's turn about z (rad): its frame's open side faces its local +y")
    height: float = setting(0.85, "height of the frame's top above the base (m)")
    rail_gap: float = setting(0.54, "the frame's inner width (m): the tile's edges rest on its bars")


@dataclass(kw_only=True)
class ContextConfig:
    """What changes from episode to episode, besides the view: what a demonstration is in a context of."""

    target_distance: tuple[float, float] = setting((0.36, 0.42), "range of the target cell centre's horizontal "
                                                                 "distance from the robot's base (m)")
    target_azimuth: tuple[float, float] = setting((-0.15, 0.15), "range of its direction from the base (rad, from +x)")
    grid_yaw: float = setting(0.03, "the grid's turn from the orientation the expert threads best in (a cell diagonal "
                                   "across its line of reach): uniform within this (rad)")
    tile_jitter: float = setting(0.03, "the tile's start on the stand: uniform offset in x and y (m)")
    tile_yaw: float = setting(0.15, "the tile's start yaw: uniform within this (rad)")
    look: bool = setting(True, "randomize lighting and the colours of grid, tiles, slab, stand and deck")
    distractors: int = setting(2, "the largest number of random boxes and cylinders on the deck")


@dataclass(kw_only=True)
class ViewsConfig:
    """The cameras: site cameras on the lift's deck, set up somewhere else each episode."""

    names: tuple[str, ...] = setting(("iso", "bottom"), "views rendered: iso (from below and aside), bottom "
                                                       "(from underneath)")
    image_size: int = setting(48, "image height and width (px) of the observation and the demonstrations", at_least=1)
    jitter: float = setting(0.2, "camera position jitter per episode about its spot on the deck, uniform in x and y, "
                                 "half that in z (m)", at_least=0)
    aim_jitter: float = setting(0.08, "jitter of the point it looks at, uniform per axis (m)")
    render: bool = setting(True, "false: skip rendering, the images stay black")
    robot_mask: bool = setting(False, "also give the pixels that show the robot (observation robot_mask, H x W, 1: "
                                      "the robot), as a robot knows them from its kinematics and its camera's "
                                      "calibration; reward.robot_pixels=masked reads them (one more render a step)")
    episode_view: str = setting("first", "the view an episode is seen through when the reset names none: first (of "
                                         "names) or random (one of names per episode)", choices=('first', 'random'))


@dataclass(kw_only=True)
class SuctionConfig:
    """A vacuum cup between the finger pads: a weld that engages on contact and lets go above its force."""

    reach: float = setting(0.01, "the cup engages when the pads are within this of the tile's underside (m)", above=0)
    max_force: float = setting(80.0, "the cup lets go when the weld carries more than this (N)", above=0)


@dataclass(kw_only=True)
class SuccessConfig:
    """Installed, judged by physics: resting on the four flanges of the target cell, level, centred, still."""

    max_tilt_deg: float = setting(2.0, "the tile's tilt from level (deg)", above=0)
    max_offset: float = setting(0.015, "the tile centre's horizontal distance from the cell centre (m)", above=0)
    max_height_error: float = setting(0.004, "the tile's underside within this of the flanges' top (m)", above=0)
    still_time: float = setting(1.0, "seconds it must stay so after the cup let go", at_least=0)
    still_speed: float = setting(0.005, "what counts as still (m/s)", above=0)


@dataclass(kw_only=True)
class ActionsConfig:
    move_scale: float = setting(0.02, "metres of tool motion per unit action", above=0)
    turn_scale: float = setting(0.06, "radians of tool rotation per unit action (a rotation vector)", above=0)
    frame: str = setting("world", "the frame of the motion and the rotation: world, or tool (the tool's own axes, "
                                  "z out of the cup: the same motion of the held tile is the same action in every "
                                  "context)", choices=("world", "tool"))


START_POINTS = ("cart", "under_cell")
RELEASES = ("action", "at_end", "seat")


@dataclass(kw_only=True)
class SeatConfig:
    """``task.release=seat``: where a held tile must be at the segment's end for the arm to seat it.

    Models the compliant lowering an installer's hands (or a force-controlled wrist) do last: a tile already
    through the opening, above its cell, level and nearly square is centred, squared and lowered onto its
    flanges. The fit between the webs is +-2 mm and a fraction of a degree (benchmarks/tile_tolerance.py), far
    under what a 48 px camera resolves; the capture region is what the learned motion must reach."""

    max_offset: float = setting(0.03, "the tile centre's horizontal distance from the cell centre (m)", above=0)
    max_tilt_deg: float = setting(5.0, "the tile's tilt from level (deg)", above=0)
    max_yaw_deg: float = setting(5.0, "its turn from square to the grid (deg)", above=0)
    max_height: float = setting(0.10, "its underside at most this far above the webs' top (m), and not under the "
                                      "flanges' top", above=0)
    when: str = setting("end", "when a held tile in the region is seated: end (at the segment's end, or when it first "
                               "touches the grid) or inside (as soon as it is in the region: the segment ends there)",
                        choices=("end", "inside"))
    miss: str = setting("let_go", "a held tile outside the region at the segment's end: let_go (the cup lets go where "
                                  "it is: near its seat it comes to rest on the webs, which a 48 px camera cannot "
                                  "tell from seated) or hold (the cup keeps it, as an installer keeps a tile that "
                                  "did not seat: the episode ends unseated and held)", choices=("let_go", "hold"))


@dataclass(kw_only=True)
class TileTaskConfig(TaskConfig):
    start: str = setting("cart", "cart: each episode starts with the tile on its cart (the whole skill); under_cell: "
                                 "with the tile held tilted under the target cell, where the expert's carry ends "
                                 "(the part a policy learns; the context's first frame is still the cart's)", choices=START_POINTS)
    release: str = setting("action", "action: the cup follows the action's last entry; at_end: it holds whatever the "
                                     "action says until the episode's last step, which lets go, backs the arm off "
                                     "downward while the tile settles for success.still_time, and is judged then (a "
                                     "fixed-length learned segment with no release to discover); seat: as at_end, "
                                     "but a tile held within task.seat's region of its seat is first centred, "
                                     "squared and lowered onto the flanges", choices=RELEASES)
    context_pool: int = setting(0, "0: every episode a fresh context; N: each episode draws one of N fixed contexts "
                                   "(seeds 1000000 + 0..N-1), whose start is planned once and kept, so that later "
                                   "resets plan nothing (for training; evaluations draw fresh contexts)", at_least=0,
                                training_only=True)
    start_spread: float = setting(0.0, "with start=under_cell, for training: each episode starts a random share in "
                                       "[0, this] of the way along the scripted expert's learned segment (the tile "
                                       "held where the demonstrated way in passes: reference-state starts, so the "
                                       "later motion is practised from the first iteration); 0: at the carry's end. "
                                       "Evaluations start at the carry's end", at_least=0, at_most=1,
                                  training_only=True)
    start_curriculum: int = setting(0, "with start_spread > 0, for training: 0: start shares uniform in [0, "
                                       "start_spread] from the first episode; N: a reverse curriculum over each env's "
                                       "first N episodes, the range's low end moving from start_spread (the far end, "
                                       "where the least is left to do) back to 0 at a fixed pace (it reads no "
                                       "outcome: the env's success flag stays out of training)", at_least=0,
                                     training_only=True)
    start_pace: str = setting("episodes", "with start_spread > 0, for training: how the reverse curriculum's low end "
                                          "moves back (tasks/tile/curriculum.py): episodes (over start_curriculum "
                                          "episodes) or seated (a start_stage at a time, once half the recent "
                                          "episodes that started near it ended in the seat; never faster than "
                                          "start_curriculum's pace, if set)", choices=("episodes", "seated"),
                              training_only=True)
    start_stage: float = setting(0.05, "with start_pace=seated: the share of the way the low end moves back at a time",
                                 above=0, at_most=1, training_only=True)
    start_frontier: float = setting(0.0, "with start_spread > 0, for training: the share of starts drawn within a "
                                         "start_stage of the curriculum's low end, the rest uniform in [low, "
                                         "start_spread]; 0: all uniform (few start near the low end once it is far "
                                         "back, so the seated pace waits long for its frontier episodes)",
                                    at_least=0, at_most=1, training_only=True)
    max_steps: int = setting(400, "steps before an episode is truncated", at_least=1)
    control_dt: float = setting(0.05, "seconds of simulation per env step", above=0)
    grid: GridConfig = field(default_factory=GridConfig)
    tile: TileConfig = field(default_factory=TileConfig)
    stand: StandConfig = field(default_factory=StandConfig)
    context: ContextConfig = field(default_factory=ContextConfig)
    views: ViewsConfig = field(default_factory=ViewsConfig)
    suction: SuctionConfig = field(default_factory=SuctionConfig)
    success: SuccessConfig = field(default_factory=SuccessConfig)
    seat: SeatConfig = field(default_factory=SeatConfig)
    actions: ActionsConfig = field(default_factory=ActionsConfig)
