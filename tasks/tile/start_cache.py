"""Pooled contexts' planned starts, kept on disk: every env worker of a run, and every later run with the same
task, plans a pooled context once.

A pooled context (``task.context_pool``) is drawn from a fixed seed, so its start posture and the scripted
expert's path (~1,250 IK solves, 0.5-16 s) are the same wherever it is planned; before this cache each env
worker planned all of them itself, about 8 minutes of every tile PPO run. An entry is keyed by everything the
plan depends on: the task's config (less the keys that only act after the start), the robot and its model
file, the versions of MuJoCo and the IK's packages, and the source of the code that plans (the tile task, the
IK and the controller), so a change to any of them plans afresh. Where and how entries are kept: ``skillforge.disk_cache``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from skillforge.disk_cache import cache_folder, read_arrays, write_arrays
from skillforge.provenance import package_version

if TYPE_CHECKING:
    from skillforge.tasks.tile.env import TileEnv
    from skillforge.tasks.tile.expert import TileExpert

# keys that act only once the episode has started: a change to them leaves every plan valid
AFTER_THE_START = ("max_steps", "start_spread", "start_curriculum", "start_pace", "start_stage", "start_frontier",
                   "context_pool", "release", "seat", "success", "views", "suction")
PLANNING_SOURCES = ("tasks/tile/env.py", "tasks/tile/expert.py", "tasks/tile/start.py", "tasks/tile/scene.py",
                    "skillforge/ik.py", "skillforge/controller.py", "skillforge/scene.py")
PLANNING_PACKAGES = ("mujoco", "mink", "pin", "daqp", "qpsolvers", "numpy")  # the IK's answers depend on them
FORMAT = 1


def _source_digest() -> str:
    import skillforge

    roots = {"tasks/tile": Path(__file__).resolve().parent,  # installed as skillforge.tasks.tile
             "skillforge": Path(skillforge.__file__).resolve().parent}
    digest = hashlib.sha256()
    for name in PLANNING_SOURCES:
        folder, file = name.rsplit("/", 1)
        digest.update(name.encode() + b"\0" + (roots[folder] / file).read_bytes())
    return digest.hexdigest()


def plan_key(env: TileEnv) -> str:
    """What a planned start depends on, as a short digest."""
    config = {k: v for k, v in dataclasses.asdict(env.config).items() if k not in AFTER_THE_START}
    robot = env.robot.description
    where = Path(robot.mjcf_path)  # the file's bytes count, not where the checkout is: a clone elsewhere shares plans
    what = {"format": FORMAT, "task": config, "robot": repr(dataclasses.replace(robot, mjcf_path=where.name)),
            "source": _source_digest(),
            "robot_model": hashlib.sha256(where.read_bytes()).hexdigest(),
            "versions": {name: package_version(name) for name in PLANNING_PACKAGES}}
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=repr).encode()).hexdigest()[:20]


class StartCache:
    """One task config's pooled starts: ``load(pooled)`` gives (arm posture, expert) or None; ``save`` keeps one."""

    def __init__(self, env: TileEnv) -> None:
        self.env = env
        self.directory = cache_folder("tile-starts", plan_key(env))

    def _path(self, pooled: int, target: str) -> Path:
        name = f"{pooled}" if target == "None" else f"{pooled}-{hashlib.sha256(target.encode()).hexdigest()[:12]}"
        return self.directory / f"{name}.npz"

    def load(self, pooled: int, target: str) -> tuple[np.ndarray, TileExpert | None] | None:
        if self.directory is None:
            return None
        stored = read_arrays(self._path(pooled, target))
        if stored is None:  # not planned yet, or unreadable: plan it again
            return None
        from skillforge.tasks.tile.expert import TileExpert, Waypoint

        if not stored["has_expert"]:
            return stored["q_start"], None
        qs = stored["q"]
        path_points = [Waypoint(pos, rot, bool(s), str(phase), int(hold), bool(slow), None if np.isnan(q).any() else q)
                       for pos, rot, s, phase, hold, slow, q in zip(stored["pos"], stored["rot"], stored["suction"],
                                                                    stored["phase"], stored["hold"], stored["slow"], qs,
                                                                    strict=True)]
        expert = TileExpert(self.env, (path_points, bool(stored["complete"]), str(stored["failed_at"])))
        return stored["q_start"], expert

    def save(self, pooled: int, target: str, q_start: np.ndarray, expert: TileExpert | None) -> None:
        if self.directory is None:
            return
        arrays: dict[str, np.ndarray] = {"q_start": np.asarray(q_start, float), "has_expert": np.array(expert is not None)}
        if expert is not None:
            points = expert.path
            nq = len(q_start)
            arrays |= {
                "pos": np.array([w.pos for w in points], float).reshape(-1, 3),
                "rot": np.array([w.rot for w in points], float).reshape(-1, 3, 3),
                "suction": np.array([w.suction for w in points], bool),
                "phase": np.array([w.phase for w in points], str),
                "hold": np.array([w.hold for w in points], np.int64),
                "slow": np.array([w.slow for w in points], bool),
                "q": np.array([w.q if w.q is not None else np.full(nq, np.nan) for w in points], float).reshape(-1, nq),
                "complete": np.array(expert.complete), "failed_at": np.array(expert.failed_at),
            }
        write_arrays(self._path(pooled, target), arrays)
