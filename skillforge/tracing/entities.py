"""Where a trace puts things: the entity paths and timelines the tracer writes and the reader reads.

One place, so writer and reader cannot drift apart. MuJoCo names may contain "/" (attach
prefixes such as ``robot/link1``); a name is always one entity-path part, escaped with Rerun's own
rule (``world/robot\\/link1``), so no name is lost and attached bodies do not become children
of one another (body poses are world-frame, so nesting would compose them twice).
"""

from __future__ import annotations

import re

import rerun as rr

APPLICATION_ID = "skillforge"

STEP_TIMELINE = "step"  # global env step, sequence: everything logged per step
TRAIN_TIMELINE = "train_step"  # optimisation step of a learner that trains on data (TrainingLog)
EPISODE_TIMELINE = "episode"  # episode index, sequence: episode-level data (and skill events)

WORLD = "world"
CAMERAS = "cameras"
METRICS = "metrics"
EPISODES = "episodes"
EVENTS = "events"
TRAINING = "training"  # a learner's curves (training/curves/<name>) and pictures (training/images/<name>)
SKILLS = "skills"

REWARD = f"{METRICS}/reward"
SUCCESS = f"{METRICS}/success"
EPISODE_RETURN = f"{EPISODES}/return"
EPISODE_LENGTH = f"{EPISODES}/length"
EPISODE_SUCCESS = f"{EPISODES}/success"

_ESCAPED = re.compile(r"\\(.)")
_ESCAPE_LETTERS = {"n": "\n", "t": "\t", "r": "\r", "0": "\0"}


def part(name: str) -> str:
    """One entity-path part for an arbitrary name."""
    return rr.escape_entity_path_part(name)


def unescape_part(escaped: str) -> str:
    """The name a :func:`part` came from."""
    return _ESCAPED.sub(lambda m: _ESCAPE_LETTERS.get(m.group(1), m.group(1)), escaped)


def body_entity(body: str) -> str:
    """``world/<body>``: the body's world pose (Transform3D) per step."""
    return f"{WORLD}/{part(body)}"


def geom_entity(body: str, index: int) -> str:
    """``world/<body>/geoms/<i>``: a geom's static shape and pose in its body's frame."""
    return f"{body_entity(body)}/geoms/{index}"


def camera_entity(camera: str) -> str:
    """``cameras/<name>``: an rr.Image per step."""
    return f"{CAMERAS}/{part(camera)}"


def action_entity(index: int) -> str:
    """``metrics/action/<i>``: one scalar series per action dimension."""
    return f"{METRICS}/action/{index}"


def skill_entity(path: str) -> str:
    """``skills/<path>``: a skill's composition path becomes nested entities (``skills/0/seq/2``)."""
    parts = [part(p) for p in path.split("/") if p] or ["root"]
    return "/".join([SKILLS, *parts])


def skill_active_entity(path: str) -> str:
    """``skills/<path>/active``: 1 while the skill runs, 0 once it ended."""
    return f"{skill_entity(path)}/active"


def relative(entity_path: str) -> str:
    """An entity path as chunks report it (``/world/a``) in the form used here (``world/a``)."""
    return entity_path.lstrip("/")


def split(entity_path: str) -> list[str]:
    """The escaped parts of an entity path: ``world/robot\\/link1`` -> ``["world", "robot\\/link1"]``."""
    return _PART.findall(relative(entity_path))


_PART = re.compile(r"(?:[^/\\]|\\.)+")
