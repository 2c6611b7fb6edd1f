"""A scripted top-down grasp: where to put the jaw on an object, and the actions that take it there.

The grasp comes from the object's geometry in the world (privileged, so it is an expert, not a
policy): candidates along each geom's long horizontal axis (PCA), the jaw closing across it; a
candidate must fit the open jaw with nothing of the object under a finger, and the one kept holds
the weight with the least torque (centre-of-mass offset over the height the pads can grip), and
grasps with another object between or under the fingers come last. With ``task.expert.wide_cost`` a
grasp wider than 5 cm pays for each cm beyond: it must be placed within millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from skillforge.geometry import wrap_angle

if TYPE_CHECKING:
    from skillforge.tasks.grasp.env import GraspEnv

MAX_JAW_WIDTH = 0.078  # m: the jaw opens to 88 mm; leave room for the approach
FINGER_REACH = 0.058  # m: open fingers occupy 44-56 mm either side of the TCP; beyond that nothing is in the way
PAD_HALF_WIDTH = 0.012  # m: half the pad's width along the object's axis, with a little margin
ROOMY_WIDTH = 0.05  # m: a grasp up to this wide leaves the open jaw >= 19 mm to spare either side


@dataclass(frozen=True)
class GraspPose:
    """A top-down grasp: TCP position (x, y) and yaw, the width the jaw must span, and how good it is."""

    xy: np.ndarray
    yaw: float
    width: float
    score: float  # COM offset over contact height: lower holds the weight with less torque
    blocked: int = 0  # surface points of other objects between or under the fingers

    @property
    def rank(self) -> tuple[bool, float]:
        return self.blocked > 0, self.score


def turn_needed(yaw: float, current: float) -> float:
    """The jaw's turn from ``current`` to ``yaw`` the short way (the jaw is symmetric): in [-pi/2, pi/2]."""
    error = wrap_angle(yaw - current)
    return wrap_angle(error + np.pi) if abs(error) > np.pi / 2 else error


_RECENTRE_TRIES = 4  # a jaw moved onto what it spans may reach another part; it moves again at most this often


def _in_jaw(points: np.ndarray, centre: np.ndarray, axis: np.ndarray, across: np.ndarray) -> np.ndarray:
    rel = points[:, :2] - centre
    return (np.abs(rel @ axis) < PAD_HALF_WIDTH) & (np.abs(rel @ across) < FINGER_REACH)


def grasp_at(own: np.ndarray, others: np.ndarray, centre: np.ndarray, axis: np.ndarray,
             com_xy: np.ndarray) -> GraspPose | None:
    """The jaw closing across ``axis`` at ``centre``: None when the object there is too wide for it.

    ``own`` are all surface points of the object (world), so another of its parts where a finger would
    land widens what the jaw must span; points of ``others`` (the other objects) there block it.
    The jaw is centred on what it spans; a part that then comes under a finger is spanned too (or the grasp is
    refused), so a finger never lands on a part just beyond the first look.
    """
    across = np.array([-axis[1], axis[0]])
    between = _in_jaw(own, centre, axis, across)
    if between.sum() < 3:
        return None
    xy = centre
    for _ in range(_RECENTRE_TRIES):  # centre the jaw on what it spans, until nothing more comes within reach
        side = (own[between, :2] - centre) @ across
        lo, hi = side.min(), side.max()
        if hi - lo > MAX_JAW_WIDTH:
            return None
        xy = centre + 0.5 * (lo + hi) * across
        reached = _in_jaw(own, xy, axis, across)
        if not (reached & ~between).any():
            break
        between |= reached
    else:
        return None
    z = own[between, 2]
    lever = float(np.clip(z.max() - z.min(), 0.003, 0.03))
    blocked = int(_in_jaw(others, xy, axis, across).sum()) if len(others) else 0
    return GraspPose(xy, float(np.arctan2(axis[1], axis[0])), float(hi - lo),
                     float(np.linalg.norm(com_xy - xy)) / lever, blocked)


def part_grasps(part: np.ndarray, own: np.ndarray, others: np.ndarray, com_xy: np.ndarray) -> list[GraspPose]:
    """Candidate grasps along one part's long horizontal axis (PCA of its footprint)."""
    xy = part[:, :2]
    centre = xy.mean(axis=0)
    spread = xy - centre
    _, vecs = np.linalg.eigh(spread.T @ spread)
    axis = vecs[:, 1]
    along = spread @ axis
    margin = min(PAD_HALF_WIDTH, 0.25 * (along.max() - along.min()))
    stations = np.linspace(along.min() + margin, along.max() - margin, 15)
    poses = (grasp_at(own, others, centre + t * axis, axis, com_xy) for t in stations)
    return [pose for pose in poses if pose is not None]


def _world_parts(env: GraspEnv, slot: int) -> list[np.ndarray]:
    body = env.slots.body_ids[slot]
    pos, rot = env.data.xpos[body], env.data.xmat[body].reshape(3, 3)
    return [local @ rot.T + pos for local in env.slots.part_points(slot)]


JAW_TURN_COST = 0.05  # m per rad: how far the jaw would rather move than turn, when choosing between grasps


def jaw_distance(pose: GraspPose, xy: np.ndarray, yaw: float) -> float:
    """How far the jaw at ``xy``, ``yaw`` is from ``pose``: metres moved plus turning at JAW_TURN_COST."""
    return float(np.linalg.norm(pose.xy - xy)) + JAW_TURN_COST * abs(turn_needed(pose.yaw, yaw))


def nearest_good_grasp(candidates: list[GraspPose], slack: float, xy: np.ndarray, yaw: float) -> GraspPose | None:
    """Of the grasps holding within ``slack`` of the best one's score, the one nearest the jaw.

    With ``slack`` 0 this is the best-holding grasp. With some slack the expert goes to whichever good
    grasp the jaw is already nearest, so a student between two equally good grasps is not told to go
    to the one it is not near.
    """
    if not candidates:
        return None
    best = min(candidates, key=lambda pose: pose.rank)
    if slack <= 0:  # the best-holding grasp, even where another one scores exactly as well
        return best
    good = [pose for pose in candidates if pose.blocked == best.blocked and pose.score <= best.score + slack]
    return min(good, key=lambda pose: (jaw_distance(pose, xy, yaw), pose.rank))


def with_wide_cost(pose: GraspPose, cost: float) -> GraspPose:
    """``pose`` with ``cost`` added to its score per cm it is wider than ROOMY_WIDTH: a grasp spanning
    nearly the whole opening must be placed within millimetres, one a student rarely makes."""
    excess = max(0.0, pose.width - ROOMY_WIDTH) / 0.01
    return replace(pose, score=pose.score + cost * excess) if excess and cost else pose


def object_grasp(env: GraspEnv, slot: int) -> GraspPose | None:
    """The grasp on the object in ``slot`` as it lies now: unblocked if it can be, then best-holding
    (with ``task.expert.grasp_slack``: the nearest of those almost as good)."""
    parts = _world_parts(env, slot)
    own = np.concatenate(parts)
    others = [points for other in env.active_slots if other != slot for points in _world_parts(env, other)]
    other_points = np.concatenate(others) if others else np.zeros((0, 3))
    com_xy = env.data.xipos[env.slots.body_ids[slot]][:2]
    candidates = [with_wide_cost(pose, env.config.expert.wide_cost)
                  for part in parts for pose in part_grasps(part, own, other_points, com_xy)]
    target = env.controller
    return nearest_good_grasp(candidates, env.config.expert.grasp_slack, target.target_pos[:2], target.target_yaw)


def choose_grasp(env: GraspEnv) -> GraspPose | None:
    """The grasp on the target object nearest the TCP (in x, y), preferring objects with an unblocked grasp."""
    tcp_xy = env.controller.target_pos[:2]
    poses = [pose for pose in (object_grasp(env, slot) for slot in env.target_slots) if pose is not None]
    return min(poses, key=lambda pose: (pose.blocked > 0, float(np.linalg.norm(pose.xy - tcp_xy))), default=None)


def soft_saturate(command: np.ndarray) -> np.ndarray:
    """The identity on [-1, 1], logarithmic beyond (2 at e, 3 at e²): clipped to [-1, 1] it is the clipped
    command, so the env moves the same, but a label of it still says how far there is to go."""
    magnitude = np.abs(command)
    return np.where(magnitude <= 1.0, command, np.sign(command) * (1.0 + np.log(np.maximum(magnitude, 1.0))))


def servo_action(env: GraspEnv, xy: np.ndarray, yaw: float) -> np.ndarray:
    """The action moving the TCP toward ``xy`` with the jaw at ``yaw`` (either way round), then down and closed.

    Clipped to [-1, 1], or with ``task.expert.soft_clip`` compressed beyond it (:func:`soft_saturate`).
    """
    config, target = env.config, env.controller
    yaw_error = turn_needed(yaw, target.target_yaw)
    move = (np.asarray(xy) - target.target_pos[:2]) / config.actions.move_scale
    turn = yaw_error / config.actions.yaw_scale
    saturate = soft_saturate if config.expert.soft_clip else (lambda command: np.clip(command, -1.0, 1.0))
    dxy, dyaw = saturate(move), float(saturate(np.asarray(turn)))
    if config.actions.auto_descend:
        return np.array([dxy[0], dxy[1], dyaw], dtype=np.float32)
    aligned = np.linalg.norm(move) * config.actions.move_scale < 0.01 and abs(yaw_error) < 0.05
    floor = env.tray.floor_z + config.actions.grasp_height
    at_bottom = target.target_pos[2] <= floor + 1e-4
    dz = -1.0 if aligned else 0.0
    close = 1.0 if aligned and at_bottom else -1.0
    return np.array([dxy[0], dxy[1], dz, dyaw, close], dtype=np.float32)


def expert_action(env: GraspEnv) -> np.ndarray:
    """Servo over the nearest target object's grasp; with none, descend where the gripper is."""
    pose = choose_grasp(env)
    if pose is None:
        return servo_action(env, env.controller.target_pos[:2], env.controller.target_yaw)
    return servo_action(env, pose.xy, pose.yaw)


def scripted_grasp(env: GraspEnv, xy: np.ndarray | None = None, yaw: float | None = None) -> dict[str, Any]:
    """Run the episode to its end with the expert (or toward a fixed ``xy``/``yaw``); returns the last info."""
    info: dict[str, Any] = {}
    for _ in range(env.config.max_steps):
        action = expert_action(env) if xy is None else servo_action(env, xy, float(yaw or 0.0))
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return info
