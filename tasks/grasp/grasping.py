"""The physics phases inside one env step or reset: objects settling, and the scripted close-lift-hold.

Success is judged the honest way: after the lift the arm holds still for ``hold_time``; an object
counts only if its centre of mass is then ``lift_threshold`` above the table, it touches both
fingers, and it moved less than ``max_slip`` relative to the TCP during the hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from skillforge.geometry import top_down_rotation

if TYPE_CHECKING:
    from skillforge.tasks.grasp.env import GraspEnv

_CTRL_EVERY = 5  # physics steps between joint-target updates during the lift (10 ms at 2 ms)
_SETTLED_SPEED = 0.05  # m/s: objects slower than this have come to rest


@dataclass(frozen=True)
class GraspOutcome:
    """What a close-and-lift achieved."""

    success: bool
    grasped: bool  # a target object touched both fingers once the jaw closed
    lifted: str  # name of the object that counted, or ""
    slip: float  # m: largest motion relative to the TCP during the hold, among held targets
    height: float  # m: highest target centre of mass above the table after the hold


def settle(env: GraspEnv, slots: list[int]) -> float:
    """Let dropped objects come to rest: ``settle_time``, extended (up to 3x) while any still moves."""
    dt = env.model.opt.timestep
    env.simulate(max(1, round(env.config.objects.settle_time / dt)))
    elapsed = env.config.objects.settle_time
    dofs = np.concatenate([np.arange(env.slots.dof_adr[s], env.slots.dof_adr[s] + 3) for s in slots]) if slots else []
    while elapsed < 3 * env.config.objects.settle_time and len(dofs):
        speeds = np.linalg.norm(env.data.qvel[dofs].reshape(-1, 3), axis=1)
        if speeds.max() < _SETTLED_SPEED:
            break
        env.simulate(max(1, round(0.05 / dt)))
        elapsed += 0.05
    return elapsed


def touching_both_fingers(env: GraspEnv) -> set[int]:
    """Slots whose object is in contact with both finger bodies (pads or fingers)."""
    n = env.data.ncon
    if n == 0:
        return set()
    bodies = env.model.geom_bodyid[env.data.contact.geom[:n]]
    touching = []
    for finger in env.finger_bodies:
        other = np.concatenate([bodies[bodies[:, 0] == finger, 1], bodies[bodies[:, 1] == finger, 0]])
        touching.append(set(other.tolist()))
    both = touching[0] & touching[1]
    return {slot for slot in env.active_slots if env.slots.body_ids[slot] in both}


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def _lift_waypoints(env: GraspEnv) -> list[np.ndarray]:
    """Joint positions along a straight vertical line from the closed grasp to ``lift_to``."""
    robot, controller = env.robot, env.controller
    start = env.tcp_pos()
    top = np.array([start[0], start[1], env.tray.table_top + env.config.lift.end_height])
    rotation = top_down_rotation(controller.target_yaw)
    q = env.arm_qpos()
    waypoints = [q]
    for fraction in (1 / 3, 2 / 3, 1.0):
        target = start + fraction * (top - start) - robot.base_pos
        q = robot.ik.solve(q, target, rotation, max_iterations=30, restarts=0).q_arm
        waypoints.append(q)
    return waypoints


def close_and_lift(env: GraspEnv) -> GraspOutcome:
    """Close the jaw, lift on a minimum-jerk profile, hold, and judge the grasp."""
    cfg, dt = env.config, env.model.opt.timestep
    env.set_gripper(closed=True)  # the fingers travel at the robot's gripper speed, then squeeze for close_time
    env.simulate(max(1, round((env.gripper_travel_time() + cfg.lift.close_time) / dt)))
    targets = set(env.target_slots)
    grasped = bool(touching_both_fingers(env) & targets)

    waypoints = _lift_waypoints(env)
    steps = max(_CTRL_EVERY, round(cfg.lift.duration / dt))
    for done in range(0, steps, _CTRL_EVERY):
        s = _min_jerk((done + _CTRL_EVERY) / steps) * (len(waypoints) - 1)
        i = min(int(s), len(waypoints) - 2)
        env.set_arm_targets(waypoints[i] + (s - i) * (waypoints[i + 1] - waypoints[i]))
        env.simulate(_CTRL_EVERY)

    bodies = env.slots.body_ids[env.target_slots]
    before = env.data.xipos[bodies] - env.tcp_pos()
    env.simulate(max(1, round(cfg.lift.hold_time / dt)))
    slip_all = np.linalg.norm(env.data.xipos[bodies] - env.tcp_pos() - before, axis=1)
    heights = env.data.xipos[bodies, 2] - env.tray.table_top
    held = touching_both_fingers(env)
    lifted, slip = "", 0.0
    for row, slot in enumerate(env.target_slots):
        if slot in held:
            slip = max(slip, float(slip_all[row]))
            if heights[row] >= cfg.lift.success_height and slip_all[row] <= cfg.lift.max_slip and not lifted:
                lifted = env.slots.objects[slot].name
    env.controller.reset(env.arm_qpos())
    return GraspOutcome(success=bool(lifted), grasped=grasped, lifted=lifted, slip=slip,
                        height=float(heights.max()) if len(heights) else 0.0)
