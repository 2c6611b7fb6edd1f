"""Small pieces of geometry every part shares: angles and the top-down tool orientation (numpy only)."""

from __future__ import annotations

import numpy as np

_FLIP_ABOUT_Y = np.diag([-1.0, 1.0, -1.0])  # tool z down, tool y along world y


def wrap_angle(angle: float) -> float:
    """``angle`` in [-pi, pi)."""
    return float((angle + np.pi) % (2.0 * np.pi) - np.pi)


def top_down_rotation(yaw: float) -> np.ndarray:
    """Tool orientation (3, 3) with the approach axis (tool z) along -world z, turned by ``yaw`` about world z.

    At yaw 0 the closing axis (tool y) is world y and tool x is -world x, which is the iiwa's home.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rz @ _FLIP_ABOUT_Y


def yaw_of(rot: np.ndarray) -> float:
    """The yaw :func:`top_down_rotation` would give for ``rot``, read from its closing axis (tool y)."""
    closing = np.asarray(rot)[:, 1]
    return float(np.arctan2(-closing[0], closing[1]))


def rotation_angle(rot_a: np.ndarray, rot_b: np.ndarray) -> float:
    """Angle (rad) of the rotation taking ``rot_a`` to ``rot_b``."""
    cos = (np.trace(rot_a.T @ rot_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def yaw_of_quaternion(quat_wxyz: np.ndarray) -> float:
    """The yaw about world z of a body whose orientation is a rotation about z (MuJoCo's w, x, y, z order)."""
    return wrap_angle(2.0 * float(np.arctan2(quat_wxyz[3], quat_wxyz[0])))
