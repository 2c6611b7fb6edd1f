"""Where the new tile and the empty target cell are in a small RGB frame: the judge of the seed paper's metric.

The paper (section 4, Fig. 6) scores a translated video by locating the ceiling tile in its final frame and the
target grid cell in the target context's first frame, and calling it a success when the two are close. This does
both with colour thresholds and contours, no learning, relying on the colour bands ``look.py`` keeps: the new
tile is magenta; an empty cell is the dark slab seen through an opening framed by pale tiles and T-bars. Both are
squares seen in perspective, so a centre is where the fitted quadrilateral's diagonals cross (``quadrilateral.py``).

Pixel coordinates are (column, row) with pixel ``k`` covering ``[k, k + 1)``, as the ground truth's ``tile_px``
and ``cell_px`` are (the top-left pixel's centre is (0.5, 0.5)). Example::

    tile, cell = detect_tile(final_frame), detect_cell(first_frame)
    success = tile is not None and cell is not None and tile.distance_to(cell) < threshold
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from skillforge.tasks.tile.quadrilateral import DEFAULT_FIT, QuadFit, quad_corners, square_center

TILE_COLOUR = (255, 0, 0)  # RGB of the tile's box in draw_detections: red, as in the paper's Fig. 6
CELL_COLOUR = (0, 255, 0)  # green, the paper's target grid


@dataclass(frozen=True)
class Detection:
    """One located thing: its centre (column, row), its box ``(x0, y0, x1, y1)`` with ``x1, y1`` exclusive (the
    region is ``image[y0:y1, x0:x1]``), and its area in pixels."""

    center: tuple[float, float]
    box: tuple[int, int, int, int]
    area: float

    def distance_to(self, other: Detection) -> float:
        """Pixels between the two centres: what the paper thresholds."""
        return float(np.hypot(self.center[0] - other.center[0], self.center[1] - other.center[1]))


@dataclass(frozen=True)
class Colours:
    """The rendered colour bands (OpenCV HSV: hue 0-179, saturation and value 0-255), measured on 20 demos' frames
    (``benchmarks/detector_accuracy.py``) and on installed tiles forced to their most magenta under dim light."""

    tile_hue: tuple[int, int] = (140, 165)  # look.py's 0.84-0.9 (151-162) renders at 150-154: red and blue clip
    tile_min_saturation: int = 28  # light washes the tile's corners to S ~20 (keep most); pale tiles tinted magenta
    # render at S <= 16
    tile_min_value: int = 120  # the tile is lit from below (V 220-255); a magenta-tinted slab is dark
    pale_min_value: int = 150  # installed tiles and T-bars are lit pale grey to white (V 180-255)
    pale_max_saturation: int = 60  # ... and nearly grey: skin and the robot's orange render at S >= 88
    dark_max_value: int = 110  # the slab seen through the cell renders at V 20-90
    dark_max_saturation: int = 90  # ... at S <= 70 (look.py: <= 0.3); the sleeves (V 70-110) render at S ~113


@dataclass(frozen=True)
class TileShape:
    """What makes a magenta component the tile."""

    min_area: float = 4.0  # px: fewer is a speck, not a tile (it covers 40-400 px at 48 px)
    close: int = 3  # px: a closing kernel, so a thin sleeve or tool across the tile leaves it one component


@dataclass(frozen=True)
class CellShape:
    """What makes a dark region the empty cell: enclosed by pale ceiling, about square, of a cell's size."""

    min_area: float = 20.0  # px: a cell at the farthest camera covers ~50 px at 48 px
    max_area: float = 700.0  # px: at the nearest ~350; the slab around the grid and the deck are larger
    min_solidity: float = 0.8  # area over convex-hull area: a cell is a convex quadrilateral, a dark sleeve's or
    # the deck's patch between the robot's links need not be
    min_pale_ring: float = 0.6  # share of the ring around the region that is pale: the cell is framed by the
    # ceiling on every side (a hand or tool may cover a little of it)
    ring: int = 2  # px: the ring's width
    max_edge_pixels: int = 6  # a cell may run off the image at a corner (then its sides must give its corners);
    # the slab beyond the grid and the deck run along the image's border


@dataclass(frozen=True)
class Classes:
    """A frame's pixels by what they may be (bool, H x W each)."""

    tile: np.ndarray  # the new tile's magenta
    pale: np.ndarray  # installed tiles and T-bars
    dark: np.ndarray  # the slab (through the cell or beyond the grid), the deck, shadows
    occluder: np.ndarray  # anything else: hands, sleeves, the robot, the stand, distractors

    @staticmethod
    def of(image: np.ndarray, colours: Colours = Colours()) -> Classes:
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"the detector takes an (H, W, 3) uint8 RGB image, not {image.dtype}{list(image.shape)}")
        hsv = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2HSV)
        hue, saturation, value = hsv[..., 0], hsv[..., 1], hsv[..., 2]
        c = colours
        tile = ((hue >= c.tile_hue[0]) & (hue <= c.tile_hue[1]) & (saturation >= c.tile_min_saturation)
                & (value >= c.tile_min_value))
        pale = (value >= c.pale_min_value) & (saturation <= c.pale_max_saturation)
        dark = (value <= c.dark_max_value) & (saturation <= c.dark_max_saturation) & ~tile
        return Classes(tile=tile, pale=pale & ~tile, dark=dark, occluder=~(tile | pale | dark))


def _detection(region: np.ndarray, occluder: np.ndarray, fit: QuadFit) -> Detection:
    rows, cols = np.nonzero(region)
    return Detection(center=square_center(region, occluder, fit),
                     box=(int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1),
                     area=float(region.sum()))


def detect_tile(image: np.ndarray, colours: Colours = Colours(), shape: TileShape = TileShape(),
                fit: QuadFit = DEFAULT_FIT) -> Detection | None:
    """The new tile: the largest magenta component after a closing; None when there is none of a tile's size."""
    classes = Classes.of(image, colours)
    mask = classes.tile.astype(np.uint8)
    if shape.close > 1:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((shape.close, shape.close), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= 1:
        return None
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[best, cv2.CC_STAT_AREA] < shape.min_area:
        return None
    return _detection(labels == best, classes.occluder, fit)


def _edge_pixels(region: np.ndarray) -> int:
    return int(region[0].sum() + region[-1].sum() + region[1:-1, 0].sum() + region[1:-1, -1].sum())


def _hull_pixels(region: np.ndarray) -> float:
    """Pixels inside the region's convex hull, counted the way the region's own pixels are."""
    hull = np.zeros_like(region, dtype=np.uint8)
    cv2.fillConvexPoly(hull, cv2.convexHull(cv2.findNonZero(region.astype(np.uint8))), 1)
    return float(hull.sum())


def _is_cell(region: np.ndarray, classes: Classes, shape: CellShape, fit: QuadFit) -> bool:
    area = float(region.sum())
    if not shape.min_area <= area <= shape.max_area or area / _hull_pixels(region) < shape.min_solidity:
        return False
    kernel = np.ones((2 * shape.ring + 1, 2 * shape.ring + 1), np.uint8)
    ring = (cv2.dilate(region.astype(np.uint8), kernel) > 0) & ~region
    if classes.pale[ring].mean() < shape.min_pale_ring:
        return False
    edge = _edge_pixels(region)
    if edge > shape.max_edge_pixels:
        return False
    return edge == 0 or quad_corners(region, classes.occluder, fit) is not None


def detect_cell(image: np.ndarray, colours: Colours = Colours(), shape: CellShape = CellShape(),
                fit: QuadFit = DEFAULT_FIT) -> Detection | None:
    """The empty target cell: the largest dark region of a cell's size, convex and ringed by pale ceiling, that does
    not run along the image's border (the slab beyond the grid and the deck do); None when there is none."""
    classes = Classes.of(image, colours)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(classes.dark.astype(np.uint8), connectivity=4)
    for k in sorted(range(1, count), key=lambda k: -stats[k, cv2.CC_STAT_AREA]):
        region = labels == k
        if _is_cell(region, classes, shape, fit):
            return _detection(region, classes.occluder, fit)
    return None


def draw_detections(image: np.ndarray, tile: Detection | None, cell: Detection | None, scale: int = 4) -> np.ndarray:
    """The image enlarged ``scale`` times (nearest), the tile's box drawn red and the cell's green (Fig. 6)."""
    big = cv2.resize(np.ascontiguousarray(image, dtype=np.uint8), None, fx=scale, fy=scale,
                     interpolation=cv2.INTER_NEAREST)
    for found, colour in ((cell, CELL_COLOUR), (tile, TILE_COLOUR)):
        if found is not None:
            x0, y0, x1, y1 = found.box
            cv2.rectangle(big, (x0 * scale, y0 * scale), (x1 * scale - 1, y1 * scale - 1), colour, thickness=1)
    return big
