"""Built-in skills: move_to, open_gripper, close_gripper, lift, place, retreat, wait, policy."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, is_dataclass, replace

import numpy as np

from skillforge.capabilities import ApproachYaws, ImageView, Retreats
from skillforge.errors import SkillError
from skillforge.fields import valid
from skillforge.hooks import hookimpl
from skillforge.skills.base import Outcome, Skill, SkillConfig, SkillResult, as_vector

GRIPPER_SETTLE_STEPS = 3  # control periods a gripper needs before its opening means anything


def _target(ex, pos, above: str | None, height: float) -> np.ndarray:
    base = as_vector(pos, 3, "pos") if pos is not None else ex.task.locate(above)
    return base + np.array([0.0, 0.0, height])


@dataclass(kw_only=True)
class MoveToConfig(SkillConfig):
    pos: list[float] | None = field(default=None, metadata={"help": "world TCP target (m); or give above="})
    above: str | None = field(default=None, metadata={"help": "a thing the task can locate (e.g. nearest, bin)"})
    height: float = field(default=0.10, metadata=valid("metres above pos/above", at_least=0))
    yaw: float | None = field(default=None, metadata={"help": "tool yaw (rad); None keeps it (or the task's grasp yaw)"})
    tolerance: float = field(default=0.01, metadata=valid("done within this distance (m)", above=0))
    yaw_offset: float = field(default=0.0, metadata={"help": "added to the yaw (rad): approach at another pose"})


class MoveTo(Skill):
    """Move the TCP (top-down) to a point or above a named thing, through IK."""

    name = "move_to"

    def check_start(self, ex):
        if self.config.pos is None and self.config.above is None:
            return "give pos=[x,y,z] or above=NAME"
        return None

    def begin(self, ex):
        self.target = _target(ex, self.config.pos, self.config.above, self.config.height)
        self.yaw = self.config.yaw
        if self.yaw is None and self.config.above is not None and isinstance(ex.task, ApproachYaws):
            self.yaw = ex.task.grasp_yaw(self.config.above)  # across the object's narrow side
        if self.config.yaw_offset:
            base = self.yaw if self.yaw is not None else ex.task.skill_controller.target_yaw
            self.yaw = base + self.config.yaw_offset

    def step(self, ex):
        ex.control(self.target, self.yaw)

    def finished(self, ex):
        error = float(np.linalg.norm(ex.tcp() - self.target))
        return SkillResult(Outcome.SUCCESS, f"within {error * 1000:.1f} mm") if error < self.config.tolerance else None


@dataclass(kw_only=True)
class GripperConfig(SkillConfig):
    max_steps: int = field(default=12, metadata=valid("control steps before the skill times out", at_least=1))
    require_object: bool = field(default=False, metadata={"help": "close: fail when the jaws close on nothing"})


class _Gripper(Skill):
    closed: bool

    def begin(self, ex):
        self.hold = ex.tcp()
        self.steps = 0
        self.last_opening = ex.task.gripper_opening()

    def step(self, ex):
        self.last_opening = ex.task.gripper_opening()
        ex.control(self.hold, None, gripper_closed=self.closed)
        self.steps += 1

    def finished(self, ex):
        if self.steps < GRIPPER_SETTLE_STEPS:
            return None
        opening = ex.task.gripper_opening()
        if abs(opening - self.last_opening) > 5e-4:
            return None  # fingers still moving
        if not self.closed:
            return SkillResult(Outcome.SUCCESS, "open")
        empty = ex.task.gripper_empty()
        if empty and self.config.require_object:
            return SkillResult(Outcome.FAILURE, "jaws closed on nothing")
        return SkillResult(Outcome.SUCCESS, "closed on nothing" if empty else f"holding ({opening * 2000:.0f} mm gap)")


class OpenGripper(_Gripper):
    """Open the jaws and wait until the fingers stop."""

    name = "open_gripper"
    closed = False


class CloseGripper(_Gripper):
    """Close the jaws and wait until the fingers stop (on an object or fully closed)."""

    name = "close_gripper"
    closed = True


@dataclass(kw_only=True)
class LiftConfig(SkillConfig):
    height: float = field(default=0.2, metadata=valid("metres to lift the TCP", above=0))
    tolerance: float = field(default=0.01, metadata=valid("done within this distance (m)", above=0))
    require_object: bool = field(default=True, metadata={"help": "fail if the jaws are (or become) empty"})


class Lift(Skill):
    """Raise the TCP straight up by ``height``, gripper held closed; fails when it holds nothing."""

    name = "lift"

    heading = "up"  # how the outcome names the way it moved

    def begin(self, ex):
        self.target = ex.tcp() + np.array([0.0, 0.0, self.config.height])

    def step(self, ex):
        ex.control(self.target, None)

    def finished(self, ex):
        if self.config.require_object and ex.task.gripper_empty():
            return SkillResult(Outcome.FAILURE, "nothing in the gripper")
        if np.linalg.norm(ex.tcp() - self.target) < self.config.tolerance:
            return SkillResult(Outcome.SUCCESS, f"{self.heading} {self.config.height:.2f} m")
        return None


@dataclass(kw_only=True)
class PlaceConfig(SkillConfig):
    at: str | None = field(default=None, metadata={"help": "a thing the task can locate (e.g. bin)"})
    pos: list[float] | None = field(default=None, metadata={"help": "or a world point (m)"})
    height: float = field(default=0.08, metadata=valid("release height above the point (m)", at_least=0))
    clearance: float = field(default=0.25, metadata=valid("travel height above the point (m)", at_least=0))
    yaw: float | None = field(default=None, metadata={"help": "tool yaw (rad); None: the task's or the current"})
    release: bool = field(default=True, metadata={"help": "open the jaws at the end (false: hold there)"})
    max_steps: int = field(default=120, metadata=valid("control steps before the skill times out", at_least=1))


class Place(Skill):
    """Carry what is held over a point at a travel height, descend, release."""

    name = "place"

    def check_start(self, ex):
        return None if (self.config.at or self.config.pos is not None) else "give at=NAME or pos=[x,y,z]"

    def begin(self, ex):
        self.high = _target(ex, self.config.pos, self.config.at, self.config.clearance)
        self.low = _target(ex, self.config.pos, self.config.at, self.config.height)
        self.yaw = self.config.yaw
        if self.yaw is None and self.config.at is not None and isinstance(ex.task, ApproachYaws):
            self.yaw = ex.task.place_yaw(self.config.at)
        self.phase, self.release_steps = "carry", 0

    def step(self, ex):
        if self.phase == "carry":
            ex.control(self.high, self.yaw)
            if np.linalg.norm(ex.tcp() - self.high) < 0.02:
                self.phase = "descend"
        elif self.phase == "descend":
            ex.control(self.low, self.yaw)
            if np.linalg.norm(ex.tcp() - self.low) < 0.015:
                self.phase = "release" if self.config.release else "placed"
        else:
            ex.control(self.low, self.yaw, gripper_closed=False)
            self.release_steps += 1

    def finished(self, ex):
        if self.phase == "placed":
            return SkillResult(Outcome.SUCCESS, "in place, still held")
        if self.phase == "release" and self.release_steps >= GRIPPER_SETTLE_STEPS + 2:
            return SkillResult(Outcome.SUCCESS, "released")
        return None


@dataclass(kw_only=True)
class RetreatConfig(LiftConfig):
    height: float = field(default=0.15, metadata=valid("metres to move the TCP away (up, or the task's way)", above=0))
    require_object: bool = field(default=False, metadata={"help": "fail if the jaws are (or become) empty"})


class Retreat(Lift):
    """Move straight away from what was just handled: up, or the task's own way (``Retreats``); a lift that needs
    nothing in the jaws."""

    name = "retreat"

    def begin(self, ex):
        away = ex.task.retreat_direction() if isinstance(ex.task, Retreats) else np.array([0.0, 0.0, 1.0])
        away = np.asarray(away, dtype=float)
        self.target = ex.tcp() + self.config.height * away
        self.heading = {1.0: "up", -1.0: "down"}.get(float(np.round(away[2], 3)), f"along {np.round(away, 2).tolist()}")


@dataclass(kw_only=True)
class PolicyConfig(SkillConfig):
    checkpoint: str = field(default="pretrained:grasp", metadata={"help": "run dir, .pt file or pretrained:NAME"})
    max_steps: int = field(default=0, metadata=valid(
        "env steps before the skill times out; 0: the policy's training episode (its task.max_steps; 40 if its file "
        "has no config)", at_least=0))
    device: str = field(default="cpu", metadata={"help": "torch device"})
    check_view: bool = field(default=True, metadata={
        "help": "refuse to start when the task's camera or image keys differ from the policy's training run"})
    check_deployed: bool = field(default=True, metadata={
        "help": "refuse to start when a task key the policy file is deployed with (skillforge show prints its "
                "deployed_with) has another value in this task"})
    check_acting: bool = field(default=True, metadata={
        "help": "refuse to start when a task key that defines what the policy's actions and observations mean (the "
                "task's acting_keys: its action scales, its episode length) differs from the policy's training run"})


_MISSING = object()


def _lookup(data: dict, dotted: str) -> object:
    for part in dotted.split("."):
        if not isinstance(data, dict) or part not in data:
            return _MISSING
        data = data[part]
    return data


def _cli(value: object) -> str:
    """A value as an override would write it (true, not True)."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def _plain(value: object) -> object:
    """A tuple as the list a stored config holds."""
    return list(value) if isinstance(value, tuple) else value


def _differing(reference: dict, values: dict) -> dict[str, tuple]:
    """Dotted keys of ``values`` whose value differs in the nested ``reference``, as (reference's, values'); a key
    ``reference`` lacks is not compared."""
    differ = {}
    for key, value in values.items():
        there = _lookup(reference, key)
        if there is not _MISSING and _plain(there) != _plain(value):
            differ[key] = (_plain(there), _plain(value))
    return differ


def acting_mismatch(trained_task: dict, task_config: dict, acting_keys: tuple[str, ...]) -> dict[str, tuple]:
    """The task's ``acting_keys`` (a section stands for all its keys) whose value in this task's config differs
    from the training run's task, as (trained value, this task's); a key the training config lacks is not compared."""
    from skillforge.config import dotted_leaves  # lazily, as prepare's compose: plugins load at every start-up

    values: dict[str, object] = {}
    for key in acting_keys:
        value = _lookup(task_config, key)
        if isinstance(value, dict):
            values.update(dotted_leaves(value, f"{key}."))
        elif value is not _MISSING:
            values[key] = value
    return {f"task.{key}": pair for key, pair in _differing(trained_task, values).items()}


def deployed_mismatch(deployed_with: dict, task_config: dict) -> dict[str, tuple]:
    """Dotted ``task.`` keys a policy file is deployed with (``export.py --task``) whose value differs in this task's
    config, as (deployed value, this task's); a key the task does not have is not compared."""
    wanted = {key.removeprefix("task."): entry["value"] for key, entry in (deployed_with or {}).items()
              if not key.startswith("reward.")}  # a reward key does not change the task the policy acts in
    return {f"task.{key}": (deployed, now) for key, (now, deployed) in _differing(task_config, wanted).items()}


def view_mismatch(trained_task: dict, view: dict) -> dict[str, tuple]:
    """Keys of the task's view (``ImageView.view_config``, dotted) whose value differs in the training run's task
    section; a key the training run's config does not have is not compared."""
    return _differing(trained_task, view)


class PolicySkill(Skill):
    """A trained policy acting in the task's own action space until the task's episode ends.

    A policy that reads images sees only pixels of its training camera, so a task whose view (``ImageView``)
    differs from the training run's is refused at the start with the overrides that match it.
    """

    name = "policy"

    def prepare(self, plugins) -> None:
        from skillforge.config import compose, without_learner

        self.policy = plugins.load_policy(self.config.checkpoint, self.config.device)
        if self.policy is None:
            raise SkillError(f"policy(checkpoint={self.config.checkpoint}): no plugin can load it; "
                             "pass a run directory, a .pt checkpoint or pretrained:NAME")
        self.trained_task: dict = {}
        if self.policy.config:  # in today's layout, whatever version wrote it
            trained = compose(plugins.registry, [], base_config=without_learner(self.policy.config), need_learner=False)
            self.trained_task = trained.to_dict()["task"]
        if self.config.max_steps == 0:  # as long as the episodes it learned in, which end it
            self.config = replace(self.config, max_steps=int(self.trained_task.get("max_steps", 40)))

    def check_start(self, ex):
        if self.config.check_view and isinstance(ex.task, ImageView) and self._sees_images():
            self._check_view(ex.task.view_config())
        if self.config.check_deployed and is_dataclass(getattr(ex.task, "config", None)):
            self._check_deployed(asdict(ex.task.config))
        if self.config.check_acting and is_dataclass(getattr(ex.task, "config", None)):
            self._check_acting(asdict(ex.task.config), getattr(type(ex.task), "acting_keys", ()))
        return "the task's episode is already over" if ex.episode_over else None

    def _sees_images(self) -> bool:
        """Whether the actor reads a camera: one that reads none (the tile policy reads proprioception) acts alike
        under any view, so its training run's view is not asked for."""
        layout = getattr(self.policy, "layout", None)
        return layout is None or layout.has_images(layout.names)

    def _check_deployed(self, task_config: dict) -> None:
        """``skillforge eval`` builds the task from the file's config, deployment keys and all; a skills run builds
        it from the command line, so a key the policy is deployed with must be passed there too."""
        differ = deployed_mismatch(self.policy.meta.get("deployed_with") or {}, task_config)
        if not self._sees_images():  # a key of its view (the evaluations' cameras): no pixel reaches this actor
            view = getattr(self.policy, "view", None) or {}
            differ = {key: pair for key, pair in differ.items() if key.removeprefix("task.") not in view}
        if differ:
            fix = " ".join(f"{key}={_cli(deployed)}" for key, (deployed, _) in differ.items())
            now = ", ".join(f"{key}={_cli(value)}" for key, (_, value) in differ.items())
            raise SkillError(f"policy(checkpoint={self.config.checkpoint}) is deployed with {fix} and this task has "
                             f"{now}; pass {fix}, or policy(..., check_deployed=false) to run it with this task's")

    def _check_acting(self, task_config: dict, acting_keys: tuple[str, ...]) -> None:
        """A policy's actions are scaled and framed by its training task's keys, and its observations may count the
        episode's steps: under other values it acts, but not as it learned to."""
        deployed = self.policy.meta.get("deployed_with") or {}
        differ = {key: pair for key, pair in acting_mismatch(self.trained_task, task_config, acting_keys).items()
                  if key not in deployed}  # check_deployed's, which the user may have waived
        if differ:
            fix = " ".join(f"{key}={_cli(trained)}" for key, (trained, _) in differ.items())
            now = ", ".join(f"{key}={_cli(value)}" for key, (_, value) in differ.items())
            raise SkillError(f"policy(checkpoint={self.config.checkpoint}) acts as trained only with {fix}, and this "
                             f"task has {now}; pass those (or config= its training run's config.yaml), or "
                             "policy(..., check_acting=false) to run it anyway")

    def _check_view(self, view: dict) -> None:
        differ = view_mismatch(self.trained_task, view)
        if differ:
            fix = " ".join(f"task.{key}={_cli(trained_value)}" for key, (trained_value, _) in differ.items())
            now = ", ".join(f"task.{key}={_cli(value)}" for key, (_, value) in differ.items())
            raise SkillError(f"policy(checkpoint={self.config.checkpoint}) was trained with another view than this "
                             f"task's ({now}); pass {fix}, or policy(..., check_view=false) to run it anyway")

    def step(self, ex):
        obs = ex.observe()
        batch = {k: v[None] for k, v in obs.items()} if isinstance(obs, dict) else obs[None]
        ex.env_step(self.policy.act(batch)[0])

    def finished(self, ex):
        if not ex.episode_over:
            return None
        if ex.last_info.get("success"):
            return SkillResult(Outcome.SUCCESS, "the task reported success")
        return SkillResult(Outcome.FAILURE, "the task's episode ended without success")


@dataclass(kw_only=True)
class WaitConfig(SkillConfig):
    seconds: float = field(default=0.5, metadata=valid("simulated seconds to hold the TCP and gripper where they are", at_least=0))
    max_steps: int = field(default=1000, metadata=valid("control steps before the skill times out", at_least=1))


class Wait(Skill):
    """Hold still for ``seconds`` of simulated time (a dwell: touch and hold, let a placed part settle)."""

    name = "wait"

    def check_start(self, ex):
        return None if self.config.seconds >= 0 else f"seconds={self.config.seconds} must be >= 0"

    def begin(self, ex):
        self.hold, self.steps = ex.tcp(), 0
        self.needed = int(np.ceil(self.config.seconds / ex.task.control_dt - 1e-9))

    def step(self, ex):
        ex.control(self.hold, None)
        self.steps += 1

    def finished(self, ex):
        if self.steps >= self.needed:
            return SkillResult(Outcome.SUCCESS, f"held {self.steps * ex.task.control_dt:.2f} s")
        return None


@hookimpl
def skillforge_register_skills(registrar) -> None:
    registrar.add("move_to", MoveTo, MoveToConfig, "move the TCP top-down to pos= or above= a named thing (IK)",
                  positional=("pos",))
    registrar.add("open_gripper", OpenGripper, GripperConfig, "open the jaws")
    registrar.add("close_gripper", CloseGripper, GripperConfig, "close the jaws on what is between them")
    registrar.add("lift", Lift, LiftConfig, "raise the TCP by height= metres, holding on", positional=("height",))
    registrar.add("place", Place, PlaceConfig, "carry over at= a named thing, descend and release", positional=("at",))
    registrar.add("retreat", Retreat, RetreatConfig, "move straight away (up, or the task's way) by height=",
                  positional=("height",))
    registrar.add("wait", Wait, WaitConfig, "hold still for seconds= of simulated time", positional=("seconds",))
    registrar.add("policy", PolicySkill, PolicyConfig, "a trained policy in the task's action space",
                  positional=("checkpoint",))
