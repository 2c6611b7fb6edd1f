"""Which group of the 3D scene a MuJoCo body belongs to, and how its pose is traced.

- robot: the bodies under the ``robot/`` prefix and their descendants; drawn for the whole run, posed every step.
- objects: bodies with a free joint (a grasped tool, the tile); drawn only during the episode they take part in
  (visible geoms at its start), posed every step, cleared when it ends.
- fixtures: the rest, the world body's geoms (floor, table, tray, grid) included; drawn once. A fixture that a
  joint can move is posed every step; one that only a reset moves (a randomized grid, a mocap target) is posed at
  each episode's start, on the episode timeline too, so that the scene is right there as well.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from skillforge.tracing import entities as ent

ROBOT_PREFIX = "robot/"


@dataclass(frozen=True)
class SceneBody:
    name: str
    body_id: int
    group: str  # ent.ROBOT, ent.OBJECTS or ent.FIXTURES
    per_step: bool  # posed every step (robot, objects, jointed fixtures); else at each episode's start

    @property
    def entity(self) -> str:
        return ent.body_entity(self.name, self.group)


def scene_bodies(model: mujoco.MjModel, names: tuple[str, ...]) -> list[SceneBody]:
    """The bodies ``names`` (and the world body, for the floor and the fixtures on it), grouped."""
    ids = [0] + [i for i in (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names) if i > 0]
    bodies = []
    for body_id in dict.fromkeys(ids):
        name = model.body(body_id).name or "world"
        if _in_robot(model, body_id):
            group, per_step = ent.ROBOT, True
        elif _has_free_joint(model, body_id):
            group, per_step = ent.OBJECTS, True
        else:
            group, per_step = ent.FIXTURES, _jointed_chain(model, body_id)
        bodies.append(SceneBody(name, body_id, group, per_step))
    return bodies


def _in_robot(model: mujoco.MjModel, body_id: int) -> bool:
    while body_id > 0:
        if model.body(body_id).name.startswith(ROBOT_PREFIX):
            return True
        body_id = int(model.body_parentid[body_id])
    return False


def _has_free_joint(model: mujoco.MjModel, body_id: int) -> bool:
    first, count = int(model.body_jntadr[body_id]), int(model.body_jntnum[body_id])
    return any(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE for j in range(first, first + count))


def _jointed_chain(model: mujoco.MjModel, body_id: int) -> bool:
    """Whether a joint of the body or of one above it can move it during an episode."""
    while body_id > 0:
        if model.body_jntnum[body_id] > 0:
            return True
        body_id = int(model.body_parentid[body_id])
    return False
