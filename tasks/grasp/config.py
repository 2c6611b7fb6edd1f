"""The grasp task's config, in groups: objects, tray, start, actions, expert, lift, cameras.

Heights are measured from the tray floor (where objects rest) except ``lift.success_height`` and
``lift.end_height``, which are measured from the table top as in the paper ("lifted 0.2 m higher
than the table"). ``task.objects=tools`` is short for ``task.objects.set=tools``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from skillforge.env import TaskConfig
from skillforge.fields import setting


@dataclass(kw_only=True)
class ObjectsConfig:
    """Which objects lie in the tray, and how they get there."""

    SHORTHAND: ClassVar[str] = "set"  # task.objects=tools means task.objects.set=tools

    set: str = setting("random", "object set: random, random_heldout, tools, tools_all, tools_train, tools_select, "
                              "tools_shapes, tools_heldout, tools_fresh or dir:PATH")
    count: int = setting(5, "objects from the set dropped into the tray", at_least=1)
    distractors: int = setting(0, "extra objects from the 'random' set; lifting one does not count as success", at_least=0)
    mesh_scale: float = setting(1.0, "dir: sets only: mesh file units to metres", above=0)
    density: float = setting(600.0, "dir: sets only: kg/m^3 for files that give no mass", above=0)
    family_seed: int = setting(0, "which procedural family the random sets are")
    random_revision: int = setting(1, "the random family's revision: 1 as every result before it, 2 adds bladed objects "
                                   "(thin blades on compact bodies), 3 adds offset blades, cranked bars, long flat "
                                   "bodies and hollow frames to 1")
    pool_size: int = setting(10, "objects compiled into the model at once; each episode draws count of them", at_least=1)
    pool_episodes: int = setting(5, "episodes before a new pool is drawn from the set and compiled (1: every episode)", at_least=1)
    settle_time: float = setting(0.3, "seconds the dropped objects settle at reset", at_least=0)


@dataclass(kw_only=True)
class TrayConfig:
    center: tuple[float, float] = setting((0.58, 0.0), "tray centre (m, world xy)")
    size: tuple[float, float] = setting((0.40, 0.40), "tray inner size (m)", above=0)
    bin: bool = setting(False, "add a bin beside the tray (a place to put what was grasped)")
    bin_pos: tuple[float, float] = setting((0.25, -0.45), "bin centre on the table (m, world xy); outside the default "
                                                      "camera's view")


@dataclass(kw_only=True)
class StartConfig:
    """Where the jaw is when an episode begins."""

    height: float = setting(0.30, "TCP height above the tray floor at reset (m)", above=0)
    spread: float = setting(0.08, "the TCP starts uniformly within this distance of the tray centre in x and y (m)", at_least=0)
    yaw_range: float = setting(0.0, "the jaw's yaw at reset is uniform within this of 0 (rad); 0: always 0, as "
                                 "pybullet's Kuka in the paper's env (a student learns the turn far better, "
                                 "docs/lab/start-yaw-probe.md); 1.5708: anywhere", at_least=0)


@dataclass(kw_only=True)
class ActionsConfig:
    auto_descend: bool = setting(True, "true: action (dx, dy, dyaw), fixed descent per step; false: (dx, dy, dz, dyaw, "
                                    "close)")
    move_scale: float = setting(0.05, "metres of TCP motion per unit action", above=0)
    yaw_scale: float = setting(0.25, "radians of gripper yaw per unit action", at_least=0)
    descend_step: float = setting(0.03, "automatic descent per step (m)", above=0)
    grasp_height: float = setting(0.018, "TCP height above the tray floor where the descent stops and the gripper "
                                      "closes (m)")


@dataclass(kw_only=True)
class ExpertConfig:
    """The scripted top-down expert (expert.py), which the scripted learner runs and DAgger imitates."""

    grasp_slack: float = setting(0.0, "the expert takes the grasp nearest the jaw among those holding within this much "
                                   "of the best score (centre-of-mass offset over grip height); 0: always the "
                                   "best-holding grasp")
    wide_cost: float = setting(0.0, "added to a grasp's score per cm it is wider than 5 cm, so the expert prefers grasps "
                                 "that leave the jaw room to miss by a little; 0: width does not matter")
    soft_clip: bool = setting(False, "the expert's actions beyond [-1, 1] are compressed (logarithmically) instead of "
                                  "clipped: the env clips them, so the expert moves the same, but as DAgger labels "
                                  "they tell the student how far it still has to move and turn")


@dataclass(kw_only=True)
class LiftConfig:
    """The scripted close-lift-hold inside the step that ends the descent, and what counts as success."""

    end_height: float = setting(0.32, "TCP height above the table the lift ends at (m)")
    success_height: float = setting(0.2, "success: a target object's centre of mass ends this far above the table (m)", above=0)
    close_time: float = setting(0.15, "seconds the gripper squeezes before lifting, after its command has travelled "
                                   "to closed", at_least=0)
    duration: float = setting(0.35, "seconds the lift takes (minimum-jerk profile)", above=0)
    hold_time: float = setting(0.15, "seconds held at the top before success is judged", at_least=0)
    max_slip: float = setting(0.02, "an object moving more than this relative to the TCP during the hold slipped (m)", above=0)


@dataclass(kw_only=True)
class CamerasConfig:
    """Everything that shapes the images a policy sees (``GraspEnv.view_config``)."""

    image_size: int = setting(48, "camera image height and width (px)", at_least=8, at_most=640)
    render: bool = setting(True, "false: skip rendering, the images stay black")
    count: int = setting(1, "views around the tray, stacked along the channels", at_least=1)
    azimuth: float = setting(30.0, "first camera's direction from the tray centre (deg, from world +x); others spread "
                                "evenly")
    elevation: float = setting(55.0, "camera elevation above the tray (deg)")
    distance: float = setting(0.85, "camera distance from the tray centre (m)", above=0)
    fovy: float = setting(42.0, "vertical field of view (deg)", above=0, at_most=179)
    wrist: bool = setting(False, "also observe a view from the hand down between the fingers ('wrist_image', "
                              "image_size square): it turns with the jaw, so an object's angle in it is the turn still "
                              "needed (the paper's observation is the tray camera alone)")
    wrist_fovy: float = setting(60.0, "the wrist camera's vertical field of view (deg)")
    wrist_back: float = setting(0.045, "how far behind the tool centre point, along the approach axis, the wrist camera "
                                    "sits (m)")
    first_frame: bool = setting(False, "also observe the episode's first image ('first_image'), taken at reset before the "
                                    "arm comes down between the camera and the object: a memory of the tray")
    randomize: bool = setting(False, "per episode: jitter camera poses, light and the colours of table, tray and objects")
    jitter: float = setting(0.03, "with randomize: camera position and look-at jitter, uniform per axis (m)")


@dataclass(kw_only=True)
class GraspConfig(TaskConfig):
    max_steps: int = setting(20, "steps before the gripper closes wherever it is", at_least=1)
    control_dt: float = setting(0.1, "seconds of simulation per env step", above=0)
    objects: ObjectsConfig = field(default_factory=ObjectsConfig)
    tray: TrayConfig = field(default_factory=TrayConfig)
    start: StartConfig = field(default_factory=StartConfig)
    actions: ActionsConfig = field(default_factory=ActionsConfig)
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    lift: LiftConfig = field(default_factory=LiftConfig)
    cameras: CamerasConfig = field(default_factory=CamerasConfig)

    @property
    def max_objects(self) -> int:
        """Rows of the privileged observation: targets plus distractors."""
        return self.objects.count + self.objects.distractors


# The flat keys of every grasp config written before the groups (run directories, policy files), and where
# each lives now; ``upgrade`` moves a stored section, docs/lab/ keeps the old names.
FLAT_KEYS = {
    "objects": "objects.set", "num_objects": "objects.count", "distractors": "objects.distractors",
    "mesh_scale": "objects.mesh_scale", "density": "objects.density", "object_set_seed": "objects.family_seed",
    "random_revision": "objects.random_revision", "pool_size": "objects.pool_size",
    "pool_episodes": "objects.pool_episodes", "settle_time": "objects.settle_time",
    "tray_center": "tray.center", "tray_size": "tray.size", "bin": "tray.bin", "bin_pos": "tray.bin_pos",
    "start_height": "start.height", "start_spread": "start.spread", "start_yaw_range": "start.yaw_range",
    "auto_descend": "actions.auto_descend", "action_scale": "actions.move_scale", "yaw_scale": "actions.yaw_scale",
    "descend_step": "actions.descend_step", "grasp_height": "actions.grasp_height",
    "expert_grasp_slack": "expert.grasp_slack", "expert_wide_cost": "expert.wide_cost",
    "expert_soft_clip": "expert.soft_clip",
    "lift_to": "lift.end_height", "lift_threshold": "lift.success_height", "close_time": "lift.close_time",
    "lift_time": "lift.duration", "hold_time": "lift.hold_time", "max_slip": "lift.max_slip",
    "image_size": "cameras.image_size", "image_obs": "cameras.render", "cameras": "cameras.count",
    "camera_azimuth": "cameras.azimuth", "camera_elevation": "cameras.elevation", "camera_distance": "cameras.distance",
    "camera_fovy": "cameras.fovy", "camera_wrist": "cameras.wrist", "camera_wrist_fovy": "cameras.wrist_fovy",
    "camera_wrist_back": "cameras.wrist_back", "first_frame": "cameras.first_frame", "randomize": "cameras.randomize",
    "camera_jitter": "cameras.jitter",
}


def upgrade(section: dict[str, Any]) -> dict[str, Any]:
    """A stored ``task`` section in the grouped layout; a section already grouped is returned as it is."""
    flat = [k for k in section if k in FLAT_KEYS and not isinstance(section[k], dict)]
    if not flat:
        return section
    grouped: dict[str, Any] = {k: v for k, v in section.items() if k not in flat}
    for key in flat:
        group, name = FLAT_KEYS[key].split(".")
        grouped.setdefault(group, {})[name] = section[key]
    return grouped
