"""A pixel region read as a square seen in perspective: its four corners, and its centre where the diagonals cross.

The tile and a grid cell are squares; the camera sees them tilted, so the near half of each looks larger and the
region's centroid lies off the square's projected centre (by up to 1.5 px at 48 px). The diagonals of the projected
square still cross at its centre's projection, so the corners are worth finding: each where lines fitted to two
sides cross, a side's line fitted only to outline points that border the background, not an occluder (a hand, a
sleeve, the stand's rails), so that a corner under a hand is found where the two visible sides meet.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

Line = tuple[np.ndarray, np.ndarray]  # a point on it and its direction


@dataclass(frozen=True)
class QuadFit:
    """How a region's outline is read as a quadrilateral."""

    upsample: int = 8  # the outline is traced on the mask enlarged this much, so its points lie near pixel edges
    corner_tolerance: float = 0.06  # approxPolyDP's tolerance as a share of the hull's perimeter: ~1 px on a cell
    corner_margin: float = 0.15  # a side's line is fitted to its points away from the corners (share of its length)
    side_distance: float = 1.0  # ... within this of the rough side (px), so a notch is left out
    min_side_points: float = 2.0  # px of clean outline a side needs for its own line; fewer: the rough side's
    min_fill: float = 0.9  # the quadrilateral's area within this ratio of the region's (an occluder's cut may make
    # it larger, by the hidden part, up to 1 / min_hidden): else the outline was no quadrilateral
    min_hidden: float = 0.75
    corner_shift: float = 3.0  # px: a fitted corner this far from its rough one is a side's line gone astray


DEFAULT_FIT = QuadFit()


def _line(points: np.ndarray) -> Line:
    vx, vy, x, y = cv2.fitLine(points.astype(np.float32), cv2.DIST_L2, 0, 0.01, 0.01).ravel()
    return np.array([x, y], dtype=float), np.array([vx, vy], dtype=float)


def _crossing(a: Line, b: Line) -> np.ndarray | None:
    (pa, da), (pb, db) = a, b
    det = db[0] * da[1] - da[0] * db[1]
    if abs(det) < 1e-6:
        return None
    d = pb - pa
    return pa + (db[0] * d[1] - d[0] * db[1]) / det * da


def diagonals_cross(corners: np.ndarray) -> tuple[float, float]:
    """Where the diagonals of a quadrilateral (4, 2, corners in order) cross; its corners' mean if they do not."""
    point = _crossing((corners[0], corners[2] - corners[0]), (corners[1], corners[3] - corners[1]))
    if point is None:
        point = corners.mean(axis=0)
    return float(point[0]), float(point[1])


def _outline(region: np.ndarray, up: int) -> np.ndarray:
    big = cv2.resize(region.astype(np.uint8), None, fx=up, fy=up, interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(big, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea)


def quad_corners(region: np.ndarray, occluder: np.ndarray | None = None, fit: QuadFit = QuadFit()) -> np.ndarray | None:
    """The corners (4, 2: column, row, in order round the outline) of a region whose outline is a quadrilateral, in
    frame pixels; None when it is not one (a side hidden, a region too small to tell). ``occluder`` (bool, the
    frame's shape): pixels that may hide part of the region; outline next to them is not trusted."""
    up = fit.upsample
    outline = _outline(region, up)
    hull = cv2.convexHull(outline)
    rough = cv2.approxPolyDP(hull, fit.corner_tolerance * cv2.arcLength(hull, True), True).reshape(-1, 2)
    if len(rough) != 4:
        return None
    points = outline.reshape(-1, 2).astype(float)
    if occluder is not None:
        near_occluder = cv2.dilate(occluder.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        pixel = (points // up).astype(int)
        points = points[~near_occluder[pixel[:, 1], pixel[:, 0]]]
    sides = []
    for k in range(4):
        a, b = rough[k].astype(float), rough[(k + 1) % 4].astype(float)
        along = b - a
        length = float(np.hypot(*along))
        t = (points - a) @ along / length**2
        off = np.abs((points - a) @ np.array([-along[1], along[0]])) / length
        side = points[(t > fit.corner_margin) & (t < 1 - fit.corner_margin) & (off < fit.side_distance * up)]
        sides.append(_line(side) if len(side) >= fit.min_side_points * up else (a, along))
    found = [_crossing(sides[k - 1], sides[k]) for k in range(4)]
    if any(c is None for c in found):
        return None
    corners = np.array(found)
    fill = cv2.contourArea(corners.astype(np.float32)) / (region.sum() * up * up)
    if not fit.min_fill <= fill <= 1 / fit.min_hidden:
        return None
    if np.max(np.hypot(*(corners - rough).T)) > fit.corner_shift * up:
        return None
    return (corners + 0.5) / up  # a big pixel j's centre is at (j + 0.5) / up in the frame


def square_center(region: np.ndarray, occluder: np.ndarray | None = None, fit: QuadFit = QuadFit()) -> tuple[float, float]:
    """The projected centre of the square the region shows: where its quadrilateral's diagonals cross, else (no
    quadrilateral to be read) its centroid. Column, row; a pixel's centre at +0.5."""
    corners = quad_corners(region, occluder, fit)
    if corners is not None:
        return diagonals_cross(corners)
    rows, cols = np.nonzero(region)
    return float(cols.mean()) + 0.5, float(rows.mean()) + 0.5
