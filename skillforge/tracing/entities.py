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

STEP_TIMELINE = "step"  # global env step (or skill control period), sequence: everything logged per step
SIM_TIMELINE = "sim_time"  # simulated seconds since the run began (step x control_dt), duration
TRAIN_TIMELINE = "train_step"  # optimisation step of a learner that trains on data (TrainingLog)
EPISODE_TIMELINE = "episode"  # episode index, sequence: episode outcomes and events only (no scene)

WORLD = "world"  # the 3D scene, z up: world/robot, world/objects, world/fixtures, world/cameras
ROBOT = f"{WORLD}/robot"  # the robot's links: one group, hidden or shown together
OBJECTS = f"{WORLD}/objects"  # free bodies (what is grasped, the tile): drawn only during their episode
FIXTURES = f"{WORLD}/fixtures"  # everything else: the floor, the table, the tray, the ceiling grid
CAMERAS = f"{WORLD}/cameras"  # a frustum per camera with the images the policy learned from inside it
BODY_GROUPS = (ROBOT, OBJECTS, FIXTURES)
METRICS = "metrics"  # per step: metrics/actions/<name>, metrics/robot/..., metrics/reward, metrics/success
ACTIONS = f"{METRICS}/actions"
ROBOT_STATE = f"{METRICS}/robot"
EPISODES = "episodes"
EVENTS = "events"
TRAINING = "training"  # a learner's curves (training/curves/<name>) and pictures (training/images/<name>)
SKILLS = "skills"  # per skill: its start and end as text and as fields (skills/<path>)
SPANS = "spans"  # per skill: a bar from its start to its end at the depth of its nesting (spans/<path>)

REWARD = f"{METRICS}/reward"
SUCCESS = f"{METRICS}/success"
EPISODE_RETURN = f"{EPISODES}/return"
EPISODE_LENGTH = f"{EPISODES}/length"
EPISODE_SUCCESS = f"{EPISODES}/success"
BODY_NAME = "mujoco_body"  # the MuJoCo name of a body entity, a static field: entity paths drop prefixes

_ESCAPED = re.compile(r"\\(.)")
_ESCAPE_LETTERS = {"n": "\n", "t": "\t", "r": "\r", "0": "\0"}


def application_id(run_kind: str) -> str:
    """``skillforge-<kind>`` (``skillforge-eval-grasp``): the viewer keeps a layout per application, so each kind
    of run gets its own (letters, digits, ``-`` and ``_`` only, as Rerun's entry names want)."""
    kind = re.sub(r"[^A-Za-z0-9_-]+", "_", run_kind).strip("_")
    return f"{APPLICATION_ID}-{kind}" if kind else APPLICATION_ID


def part(name: str) -> str:
    """One entity-path part for an arbitrary name."""
    return rr.escape_entity_path_part(name)


def unescape_part(escaped: str) -> str:
    """The name a :func:`part` came from."""
    return _ESCAPED.sub(lambda m: _ESCAPE_LETTERS.get(m.group(1), m.group(1)), escaped)


def body_entity(body: str, group: str = FIXTURES) -> str:
    """``world/<group>/<leaf>``: the body's world pose (Transform3D) per step; a robot body drops the robot's
    ``robot/`` prefix (``world/robot/link7``); its MuJoCo name is the entity's static ``mujoco_body``."""
    leaf = body.removeprefix("robot/") if group == ROBOT else body
    return f"{group}/{part(leaf)}"


def geom_entity(body: str, index: int, group: str = FIXTURES) -> str:
    """``world/<group>/<body>/geoms/<i>``: a geom's shape and pose in its body's frame."""
    return f"{body_entity(body, group)}/geoms/{index}"


def camera_entity(camera: str) -> str:
    """``world/cameras/<name>``: the camera's pose; its frustum and images are :func:`camera_image_entity`."""
    return f"{CAMERAS}/{part(camera)}"


def camera_image_entity(camera: str) -> str:
    """``world/cameras/<name>/image``: the pinhole and an rr.Image per step, drawn inside the frustum."""
    return f"{camera_entity(camera)}/image"


def action_entity(name: str | int) -> str:
    """``metrics/actions/<name>``: one scalar series per action dimension, named by the task."""
    return f"{ACTIONS}/{part(str(name))}"


def state_entity(name: str) -> str:
    """``metrics/robot/<name>``: one series of the robot's state (``joints/<j>``, ``tcp/x``, ``gripper``)."""
    return f"{ROBOT_STATE}/{'/'.join(part(p) for p in name.split('/'))}"


def skill_entity(path: str) -> str:
    """``skills/<path>``: a skill's composition path becomes nested entities (``skills/0/seq/2``)."""
    parts = [part(p) for p in path.split("/") if p] or ["root"]
    return "/".join([SKILLS, *parts])


_POSITION = re.compile(r"(?:ep|try|round|until)?\d+")  # the executor's segments between skill names


def nesting_depth(path: str) -> int:
    """How deep a skill sits in its composition: the skill names on its path (``ep0/sequence/1/grasp`` is 2), not
    the episode and child positions between them, so that a child's bar is one row under its parent's."""
    return sum(1 for p in path.split("/") if p and not _POSITION.fullmatch(p))


def span_entity(path: str) -> str:
    """``spans/<path>``: the skill's bar, from its start to its end at minus its nesting depth."""
    parts = [part(p) for p in path.split("/") if p] or ["root"]
    return "/".join([SPANS, *parts])


def relative(entity_path: str) -> str:
    """An entity path as chunks report it (``/world/a``) in the form used here (``world/a``)."""
    return entity_path.lstrip("/")


def split(entity_path: str) -> list[str]:
    """The escaped parts of an entity path: ``world/robot\\/link1`` -> ``["world", "robot\\/link1"]``."""
    return _PART.findall(relative(entity_path))


_PART = re.compile(r"(?:[^/\\]|\\.)+")
