"""Where a tile episode starts: the arm ready under the tile on its cart, or already holding it under the cell.

``plan_start`` teleports the arm to a posture from which the scripted expert's whole path is feasible (it plans
that path to know); ``start_under_cell`` then jumps to the end of the expert's carry, as if the pick and carry
had run, for episodes of the learned segment (``task.start=under_cell``).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from skillforge.errors import ConfigError
from skillforge.tasks.tile.expert import GRIP, near_yaw, thread_axis_yaw, tool_rotation

if TYPE_CHECKING:
    from skillforge.tasks.tile.env import TileEnv

GRIP_TURNS = (0.0, np.pi / 2, -np.pi / 2, np.pi)
START_TRIES = 2  # start postures planned from before the first is kept anyway (the carry is in joint space)


def plan_start(env: TileEnv) -> None:
    """The arm ready under the tile on the cart, the tool pointing up (a teleport: resets only). IK is seeded
    from a few postures; the first that touches nothing but the tile and from which the expert's whole path
    stays inside the joint ranges is taken (the first collision-free one if none does)."""
    from skillforge.tasks.tile.expert import TileExpert

    layout, tool = env.layout, env.robot.description.tool
    square = near_yaw(layout.tile_yaw, thread_axis_yaw(layout.cell_center(env.config)[:2]))
    fallback = None
    for grip in GRIP_TURNS:  # which way round the tool holds the tile: each puts the wrist elsewhere
        rot = tool_rotation(square + grip)
        ready = layout.tile_start - (tool.pad_reach + env.config.tile.thickness / 2 + 0.10) * rot[:, 2]
        toward = float(np.arctan2(ready[1], ready[0]))
        tried = 0
        for q2, q4, q6, q7 in itertools.product((0.6, 0.0, 1.0), (-2.0, -1.2, 1.2), (1.2, -1.2), (0.0, -1.5, 1.5)):
            seed = np.array([toward, q2, 0.0, q4, 0.0, q6, q7])
            result = env.robot.ik.solve(seed, ready - env.robot.base_pos, rot, restarts=0)
            if not result.converged or env.pose_collides(result.q_arm):
                continue
            env.set_arm_qpos(result.q_arm)
            env.controller.reset(result.q_arm)
            expert = TileExpert(env)
            if expert.complete:
                env._expert = expert
                return
            fallback = fallback if fallback is not None else result.q_arm
            tried += 1
            if tried == START_TRIES:
                break
    if fallback is None:
        raise ConfigError(f"the arm cannot reach under the tile on the cart at {layout.tile_start.round(3).tolist()} without "
                          "touching the scene; move task.stand.center or task.stand.height")
    env.set_arm_qpos(fallback)


def learned_span(expert) -> tuple[int, int]:
    """The expert path's learned segment: from the carry's last waypoint to its last over the cell (where
    ``task.release=seat`` takes over), as waypoint indices."""
    end = expert.carry_end()
    over = max((k for k, w in enumerate(expert.path) if k > end and w.phase == "over_cell"), default=len(expert.path) - 1)
    return end, over


def start_under_cell(env: TileEnv, along: float = 0.0) -> None:
    """Teleport to where the expert's carry ends: the arm holding the tile tilted under the target cell (the
    pick and the carry are IK skills; what follows is the part a policy learns). The expert goes on from there.

    ``along`` in [0, 1] starts that share of the way further along the expert's learned segment instead, the
    tile held where the demonstrated way in passes (``task.start_spread``'s reference-state starts)."""
    expert = env._expert
    end = expert.carry_end() if expert is not None and expert.complete else -1
    if end >= 0 and along > 0:
        first, over = learned_span(expert)
        end = first + round(along * (over - first))
    if end < 0:
        raise ConfigError(f"task.start=under_cell: no planned carry reaches the target cell at "
                          f"{env.layout.cell_center(env.config).round(3).tolist()} "
                          f"({expert.failed_at if expert else 'no plan'}); use another seed or task.start=cart")
    point = expert.path[end]
    env.set_arm_qpos(point.q)
    tile_pos = point.pos + expert.offset * point.rot[:, 2] + GRIP * point.rot[:, 1]
    adr, dof = env.world.tile_joint.qposadr[0], env.world.tile_joint.dofadr[0]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, point.rot.ravel())
    env.data.qpos[adr:adr + 3], env.data.qpos[adr + 3:adr + 7] = tile_pos, quat
    env.data.qvel[dof:dof + 6] = 0.0
    mujoco.mj_forward(env.model, env.data)
    if not env._engage():
        raise ConfigError("task.start=under_cell: the cup does not reach the tile at the carry's end; "
                          "this is a bug in the tile task, please report it with the seed")
    env.simulate(max(1, round(0.1 / env.model.opt.timestep)))  # the weld takes the load
    env.controller.reset(env.arm_qpos())
    expert.skip_to(end + 1)
