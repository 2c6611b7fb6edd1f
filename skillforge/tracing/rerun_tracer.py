"""Trace a run to ``run.trace_path`` as a Rerun recording: scene, poses, images, robot state, metrics, skills.

Per-step data is buffered in preallocated arrays and sent with ``send_columns`` when a buffer
fills and at run end: one ``rec.log`` of a Transform3D costs ~100 µs, while a ``send_columns``
costs ~100-200 µs per entity whatever its row count, so large buffers keep a step at a few µs
(and few chunks keep the file's index, which Rerun holds in memory until the file closes, small).
Where everything goes is defined in :mod:`skillforge.tracing.entities`; which bodies are robot,
objects and fixtures in :mod:`skillforge.tracing.scene_groups`.

Timelines: ``step`` and ``sim_time`` carry everything per step; ``episode`` carries the episode outcomes,
the events and the fixtures' poses only, so no view shows a body without its pose (``log_time`` and
``log_tick`` are off). Objects exist only during their episode: drawn at its start, cleared at its end (the
recording's last episode keeps them, and its camera frames, for the viewer that opens there).

Example:
    pm = pluggy.PluginManager("skillforge")
    pm.add_hookspecs(skillforge.hookspecs)
    pm.register(RerunTracer(), name="rerun_tracer")
"""

from __future__ import annotations

import json
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import ChannelDatatype

from skillforge.errors import ConfigError, SceneError
from skillforge.hooks import hookimpl
from skillforge.runs import RunContext
from skillforge.tracing import entities as ent
from skillforge.tracing.events import EpisodeEnd, EpisodeStart, SkillEnd, SkillStart, StepRecord, TrainingLog
from skillforge.tracing.scene_geometry import body_geoms
from skillforge.tracing.scene_groups import SceneBody, scene_bodies

_IMAGE_BUFFER_BYTES = 32 * 2**20  # per camera: bounds memory for large frames
_COLOR_MODELS = {1: "L", 3: "RGB", 4: "RGBA"}
_OUTCOME_COLOURS = {"success": (44, 160, 44), "failure": (214, 39, 40), "timeout": (255, 127, 14)}
_RUNNING_COLOUR = (127, 127, 127)


class _Rows:
    """Rows waiting to be sent for one group of entities: a global step and a value per row."""

    __slots__ = ("n", "steps", "values")

    def __init__(self, shape: tuple[int, ...], dtype: Any, capacity: int) -> None:
        self.steps = np.empty(capacity, dtype=np.int64)
        self.values = np.empty((capacity, *shape), dtype=dtype)
        self.n = 0

    def push(self, step: int) -> np.ndarray:
        """Claim the next row at ``step``; the caller fills the returned view."""
        self.steps[self.n] = step
        self.n += 1
        return self.values[self.n - 1]

    @property
    def full(self) -> bool:
        return self.n == len(self.steps)

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """Hand the filled rows over and start on fresh arrays: Rerun may still read the old ones
        after ``send_columns`` returns (it wraps numpy memory without copying)."""
        steps, values = self.steps[: self.n], self.values[: self.n]
        self.steps, self.values = np.empty_like(self.steps), np.empty_like(self.values)
        self.n = 0
        return steps, values


@dataclass
class Contents:
    """What a recording holds so far: its layout is made from this, and made again when it grows."""

    cameras: list[str] = field(default_factory=list)
    actions: bool = False
    robot_state: bool = False
    skills: bool = False
    episodes: bool = False
    eye: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None  # position, look target
    fps: float | None = None  # steps per simulated second


def trace_blueprint(contents: Contents | None = None) -> rrb.Blueprint:
    """The layout of a recording, from what it holds: the 3D scene over the cameras on the left; actions, the
    robot's state, reward and success, the skills' spans, the episodes' outcomes and the events on the right
    (like LeRobot's view: cameras beside separate, named action and state plots). Opens on ``step``."""
    c = contents or Contents()
    eye = rrb.EyeControls3D(position=c.eye[0], look_target=c.eye[1], eye_up=(0.0, 0.0, 1.0)) if c.eye else None
    scene: list[Any] = [rrb.Spatial3DView(origin=ent.WORLD, name="scene", eye_controls=eye)]
    if c.cameras:
        views = [rrb.Spatial2DView(origin=ent.camera_image_entity(cam), name=cam) for cam in c.cameras]
        scene.append(rrb.Horizontal(*views, name="cameras"))
    plots: list[Any] = []
    if c.actions:
        plots.append(rrb.TimeSeriesView(origin=ent.ACTIONS, name="actions"))
    if c.robot_state:
        plots.append(rrb.TimeSeriesView(origin=ent.ROBOT_STATE, name="robot state"))
    outcome = [rrb.TimeSeriesView(origin=ent.REWARD, name="reward"),
               rrb.TimeSeriesView(origin=ent.SUCCESS, name="success")]
    if c.episodes:
        outcome += [rrb.TimeSeriesView(origin=ent.EPISODE_RETURN, name="episode return"),
                    rrb.TimeSeriesView(origin=ent.EPISODE_LENGTH, name="episode length"),
                    rrb.TimeSeriesView(origin=ent.EPISODE_SUCCESS, name="episode success")]
    plots.append(rrb.Tabs(*outcome, name="outcomes"))
    if c.skills:
        plots.append(rrb.TimeSeriesView(origin=ent.SPANS, name="skills (depth; hover for the skill)",
                                        plot_legend=rrb.PlotLegend(visible=False)))
    plots.append(rrb.TextLogView(origin="/", contents=[f"{ent.EVENTS}/**", f"{ent.SKILLS}/**"], name="events"))
    panel = rrb.TimePanel(timeline=ent.STEP_TIMELINE, fps=c.fps) if c.fps else rrb.TimePanel(timeline=ent.STEP_TIMELINE)
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*scene), rrb.Vertical(*plots), column_shares=[3, 2]),
                         panel, collapse_panels=True)


# distinct line colours for a learner's curves, in the order they first appear (Tableau 10)
CURVE_COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
                 (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))


def training_blueprint(image_names: Sequence[str], groups: Sequence[str] = ("losses",)) -> rrb.Blueprint:
    """The layout of a learner that trains on data: its pictures stacked (examples side by side), one plot per
    group of curves (a scalar ``"validation/score"`` is curve ``score`` of group ``validation``)."""
    pictures = [rrb.Spatial2DView(origin=f"{ent.TRAINING}/images/{ent.part(n)}", name=n) for n in image_names]
    curves = [rrb.TimeSeriesView(origin=f"{ent.TRAINING}/curves/{ent.part(g)}", name=g) for g in groups]
    log = rrb.TextLogView(origin="/", contents=[f"{ent.EVENTS}/**"], name="events")
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*pictures), rrb.Vertical(*curves, log)), collapse_panels=True)


class RerunTracer:
    """A plugin writing one ``trace.rrd`` per run; honours ``run.trace`` (enabled, every, images).

    Args:
        buffer_steps: steps buffered before they are sent (memory vs. per-send cost); images are
            also capped at 32 MiB per camera. Buffers are sent when full and at run end.
    """

    def __init__(self, *, buffer_steps: int = 1024) -> None:
        if buffer_steps < 1:
            raise ConfigError(f"RerunTracer buffer_steps={buffer_steps}: must be at least 1")
        self._capacity = buffer_steps
        self._rec: rr.RecordingStream | None = None
        self._reset()

    def _reset(self) -> None:
        self._every = 1
        self._images = True
        self._episode = -1
        self._step = 0
        self._dt = 0.0
        self._recording = True  # skills before the first episode are traced too
        self._contents = Contents()
        self._named: set[str] = set()  # series whose name and colour are logged
        self._drawn: set[str] = set()  # robot and fixture entities whose geometry is in the file
        self._placed: dict[str, np.ndarray] = {}  # entity -> pose last logged for it (fixtures, still cameras)
        self._model: mujoco.MjModel | None = None
        self._names: tuple[str, ...] = ()
        self._bodies: list[SceneBody] = []
        self._steady: _PoseRows | None = None  # robot and jointed fixtures: kept over episodes
        self._objects: _PoseRows | None = None  # this episode's objects: sent and cleared at its end
        self._leaving: tuple[int, list[tuple[str, bool]]] | None = None  # the ended episode's clears, logged later
        self._cameras: dict[str, int] = {}  # traced camera -> model camera id (-1: none in the model)
        self._moving_cameras: list[str] = []
        self._actions = _Series(ent.action_entity)
        self._state = _Series(ent.state_entity)
        self._scalars = _Rows((2,), np.float64, self._capacity)  # reward, success
        self._frames: dict[str, _Rows] = {}
        self._camera_poses: _Rows | None = None
        self._skill_starts: dict[str, int] = {}
        self._training_images: list[str] = []
        self._training_groups: list[str] = []  # curve groups in the layout, in the order they appeared
        self._training_curves: set[str] = set()

    @property
    def is_open(self) -> bool:
        return self._rec is not None

    # -- run ---------------------------------------------------------------------------------

    @hookimpl
    def skillforge_run_start(self, run: RunContext) -> None:
        self.close()
        if not run.trace.enabled:
            return
        if run.trace.every < 1:
            raise ConfigError(f"trace.every={run.trace.every}: must be at least 1 (1 records every episode)")
        self._every, self._images = run.trace.every, run.trace.images
        run.trace_path.parent.mkdir(parents=True, exist_ok=True)
        kind, stamp = run.run_dir.parent.name, run.run_dir.name
        # one application per kind of run: the viewer keeps a layout per application, and a grasp eval's cameras
        # are not a reach run's
        rec = rr.RecordingStream(ent.application_id(kind),
                                 recording_id=f"{stamp}-{uuid.uuid4().hex[:8]}")
        rec.set_log_time_enabled(False)  # wall clock and tick: timelines no scene is logged on
        rec.set_log_tick_enabled(False)
        rec.save(run.trace_path, default_blueprint=trace_blueprint())
        rec.send_recording_name(f"{kind}/{stamp}" if kind else stamp)
        rec.send_property("skillforge", rr.AnyValues(config=json.dumps(run.config, default=str)))
        rec.log(ent.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._rec = rec

    @hookimpl
    def skillforge_run_end(self, run: RunContext, summary: dict[str, Any]) -> None:
        if self._rec is None:
            return
        self._flush()
        self._rec.log(ent.EVENTS, rr.TextLog(f"run end: {_describe(summary)}", level="INFO"))
        table = summary.get("table_markdown") if isinstance(summary, dict) else None
        if table:
            self._rec.log(f"{ent.EVENTS}/summary", rr.TextDocument(str(table), media_type=rr.MediaType.MARKDOWN),
                          static=True)
        self.close()

    def close(self) -> None:
        """Send what is buffered, write the footer and close the file; a no-op when closed."""
        if self._rec is not None:
            self._flush()
            self._rec.flush()
            self._rec.disconnect()
            self._rec = None
        self._reset()

    def log_text(self, entity: str, text: str, level: str = "INFO") -> None:
        """A line in the recording's events (or under ``entity``), at the current step: for runners that want to
        say what the recording holds (an evaluation's sample of trials, say)."""
        if self._rec is not None:
            self._set_time(self._step)
            self._rec.log(entity, rr.TextLog(text, level=level))

    # -- episodes ----------------------------------------------------------------------------

    @hookimpl
    def skillforge_episode_start(self, run: RunContext, event: EpisodeStart) -> None:
        if self._rec is None:
            return
        self._episode = event.episode
        self._recording = event.episode % self._every == 0
        if not self._recording:
            return
        first = self._contents.eye is None
        if event.control_dt > 0 and self._contents.fps is None:
            self._dt = event.control_dt
            self._contents.fps = round(1.0 / event.control_dt, 3)
        self._bind(event.model, event.data, event.traced_bodies, event.global_step)
        if first:
            self._contents.eye = event.viewpoint or _eye(event.data, self._bodies)
            self._update_layout()
        self._set_time(event.global_step, episode=True)
        label = f": {event.label}" if event.label else ""
        self._rec.log(ent.EVENTS, rr.TextLog(f"episode {event.episode} start{label}", level="INFO"))

    @hookimpl
    def skillforge_step(self, run: RunContext, record: StepRecord) -> None:
        if self._rec is None or not self._recording:
            return
        if record.model is not self._model or record.traced_bodies != self._names:
            self._bind(record.model, record.data, record.traced_bodies, record.global_step)
        step = record.global_step
        for rows in (self._steady, self._objects):
            if rows is not None:
                rows.push(step, record.data)
                if rows.full:
                    self._send_poses(rows)
        if self._moving_cameras:
            self._push_camera_poses(step, record.data)
        self._push_action(step, record.action, record.action_names)
        if record.state is not None and len(record.state_names):
            self._push_state(step, record.state, record.state_names)
        row = self._scalars.push(step)
        row[0], row[1] = record.reward, float(record.success)
        if self._scalars.full:
            self._send_scalars()
        if self._images:
            for camera, image in record.images.items():
                self._push_frame(camera, step, image, record.model, record.data)

    @hookimpl
    def skillforge_episode_end(self, run: RunContext, event: EpisodeEnd) -> None:
        if self._rec is None or event.episode % self._every != 0:
            return
        self._end_objects(event.global_step)
        self._set_time(event.global_step, episode=True)
        verdict = "success" if event.success else "failure"
        judged = f" (judged by {event.criterion})" if event.criterion else ""
        self._rec.log(ent.EVENTS, rr.TextLog(
            f"episode {event.episode} end: {verdict}{judged}, return {event.episode_return:.4g}, length {event.length}",
            level="INFO" if event.success else "WARN"))
        if not self._contents.episodes:
            self._contents.episodes = True
            self._update_layout()
        for entity, value in ((ent.EPISODE_RETURN, event.episode_return), (ent.EPISODE_LENGTH, event.length),
                              (ent.EPISODE_SUCCESS, float(event.success))):
            self._name_series(entity, entity.rsplit("/", 1)[-1], points=True)
            self._rec.log(entity, rr.Scalars(float(value)))

    # -- skills ------------------------------------------------------------------------------

    @hookimpl
    def skillforge_skill_start(self, run: RunContext, event: SkillStart) -> None:
        if self._rec is None or not self._recording:
            return
        if not self._contents.skills:
            self._contents.skills = True
            self._update_layout()
        self._skill_starts[event.path] = event.global_step
        self._set_time(event.global_step)
        params = json.dumps(event.params, default=str)
        self._rec.log(
            ent.skill_entity(event.path),
            rr.TextLog(f"{event.skill} start {params}", level="INFO"),
            rr.AnyValues(event="start", skill=event.skill, path=event.path, params=params),
        )
        span = ent.span_entity(event.path)  # a bar at minus the nesting depth, grey while it runs
        self._rec.log(span, rr.SeriesLines(colors=[_RUNNING_COLOUR], widths=[8.0], names=[event.skill]), static=True)
        self._rec.log(span, rr.Scalars(-float(ent.nesting_depth(event.path))))

    @hookimpl
    def skillforge_skill_end(self, run: RunContext, event: SkillEnd) -> None:
        if self._rec is None or not self._recording:
            return
        start = self._skill_starts.pop(event.path, event.global_step - event.duration_steps)
        self._set_time(event.global_step)
        reason = f" ({event.reason})" if event.reason else ""
        self._rec.log(
            ent.skill_entity(event.path),
            rr.TextLog(
                f"{event.skill} {event.outcome}{reason} after {event.duration_steps} steps",
                level="INFO" if event.outcome == "success" else "WARN",
            ),
            rr.AnyValues(
                event="end",
                skill=event.skill,
                path=event.path,
                outcome=event.outcome,
                reason=event.reason,
                duration_steps=int(event.duration_steps),
                duration_s=float(event.duration_s),
                start_step=int(start),
                end_step=int(event.global_step),
                episode=int(self._episode),
            ),
        )
        span = ent.span_entity(event.path)  # the bar ends here, coloured by its outcome
        colour = _OUTCOME_COLOURS.get(event.outcome, _RUNNING_COLOUR)
        label = f"{event.skill}: {event.outcome}{reason}"
        self._rec.log(span, rr.SeriesLines(colors=[colour], widths=[8.0], names=[label]), static=True)
        self._rec.log(span, rr.Scalars(-float(ent.nesting_depth(event.path))))

    # -- training on data ---------------------------------------------------------------------

    @hookimpl
    def skillforge_training_log(self, run: RunContext, event: TrainingLog) -> None:
        if self._rec is None:
            return
        groups = [name.split("/", 1)[0] if "/" in name else "losses" for name in event.scalars]
        new_images = [n for n in event.images if n not in self._training_images]
        new_groups = [g for g in dict.fromkeys(groups) if g not in self._training_groups]
        if new_images or new_groups:  # a run that trains on data gets its own layout, grown as it reports
            self._training_images += new_images
            self._training_groups += new_groups
            self._rec.send_blueprint(training_blueprint(self._training_images, self._training_groups),
                                     make_active=True, make_default=True)
        self._rec.set_time(ent.TRAIN_TIMELINE, sequence=event.step)
        for (name, value), group in zip(event.scalars.items(), groups, strict=True):
            curve = name.split("/", 1)[1] if "/" in name else name
            entity = f"{ent.TRAINING}/curves/{ent.part(group)}/{ent.part(curve)}"
            if entity not in self._training_curves:  # a colour of its own per curve, named in the legend
                colour = CURVE_COLOURS[len(self._training_curves) % len(CURVE_COLOURS)]
                self._rec.log(entity, rr.SeriesLines(colors=[colour], names=[curve]), static=True)
                self._training_curves.add(entity)
            self._rec.log(entity, rr.Scalars(float(value)))
        if self._images:
            for name, image in event.images.items():
                side_by_side = np.concatenate(list(image), axis=1) if image.ndim == 4 else image
                self._rec.log(f"{ent.TRAINING}/images/{ent.part(name)}", rr.Image(np.ascontiguousarray(side_by_side)))

    # -- internals: time and layout -------------------------------------------------------------

    def _set_time(self, step: int, *, episode: bool = False) -> None:
        """The current time for ``rec.log``: the step (and simulated time); the episode only for what is right to
        show on the episode timeline (outcomes, events, fixtures)."""
        assert self._rec is not None
        self._step = step
        self._rec.set_time(ent.STEP_TIMELINE, sequence=step)
        if self._dt > 0:
            self._rec.set_time(ent.SIM_TIMELINE, duration=step * self._dt)
        if episode:
            self._rec.set_time(ent.EPISODE_TIMELINE, sequence=self._episode)
        else:
            self._rec.disable_timeline(ent.EPISODE_TIMELINE)

    def _times(self, steps: np.ndarray) -> list[rr.TimeColumn]:
        times = [rr.TimeColumn(ent.STEP_TIMELINE, sequence=steps)]
        if self._dt > 0:
            times.append(rr.TimeColumn(ent.SIM_TIMELINE, duration=steps * self._dt))
        return times

    def _update_layout(self) -> None:
        assert self._rec is not None
        self._rec.send_blueprint(trace_blueprint(self._contents), make_active=True, make_default=True)

    def _name_series(self, entity: str, name: str, points: bool = False) -> None:
        """A plot's series named ``name`` in its legend (once); ``points`` for one value an episode."""
        if entity in self._named:
            return
        self._named.add(entity)
        assert self._rec is not None
        if points:
            self._rec.log(entity, rr.SeriesPoints(names=[name], marker_sizes=[4.0]), static=True)
        else:
            self._rec.log(entity, rr.SeriesLines(names=[name]), static=True)

    # -- internals: the scene -------------------------------------------------------------------

    def _bind(self, model: mujoco.MjModel, data: mujoco.MjData, names: tuple[str, ...], step: int) -> None:
        """At an episode's start (or when the model or its bodies change): draw what is new, pose the fixtures,
        and start this episode's objects. The steady bodies' rows go on unless the model changed."""
        assert self._rec is not None
        changed = model is not self._model or names != self._names
        if changed:
            missing = [n for n in names if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) < 0]
            if missing:
                raise SceneError(f"traced body {missing[0]!r} is not in the model; list only existing bodies in "
                                 "traced_bodies")
            for rows in (self._steady, self._objects):
                if rows is not None and rows.n:
                    self._send_poses(rows)
            self._model, self._names = model, tuple(names)
            self._bodies = scene_bodies(model, names)
            steady = [b for b in self._bodies if b.per_step and b.group != ent.OBJECTS]
            self._steady = _PoseRows(steady, self._capacity) if steady else None
            self._bind_cameras(model)
        for body in self._bodies:
            if body.group == ent.OBJECTS:
                continue
            # fixtures: drawn on every timeline and posed on the episode timeline as well; the robot only where
            # it is posed, on the step timelines
            self._set_time(step, episode=not body.per_step)
            if body.entity not in self._drawn:
                self._drawn.add(body.entity)
                self._rec.log(body.entity, rr.AnyValues(**{ent.BODY_NAME: body.name}), static=True)
                for geom in body_geoms(model, body.body_id):
                    self._rec.log(ent.geom_entity(body.name, geom.index, body.group), geom.pose, geom.shape,
                                  static=not body.per_step)
            if not body.per_step:  # where the reset put it
                self._place(body.entity, data.xpos[body.body_id], data.xquat[body.body_id])
        self._set_time(step, episode=True)
        self._pose_cameras(data)
        self._start_objects(model, data, step)

    def _start_objects(self, model: mujoco.MjModel, data: mujoco.MjData, step: int) -> None:
        """This episode's objects: those with something visible, drawn now (they did not exist before)."""
        assert self._rec is not None
        self._clear_leaving()
        if self._objects is not None and self._objects.n:
            self._send_poses(self._objects)
        self._set_time(step)
        present = []
        for body in self._bodies:
            if body.group != ent.OBJECTS:
                continue
            geoms = list(body_geoms(model, body.body_id))
            if not geoms:
                continue  # parked out of sight this episode
            present.append(body)
            self._rec.log(body.entity, rr.AnyValues(**{ent.BODY_NAME: body.name}), static=True)
            for geom in geoms:
                self._rec.log(ent.geom_entity(body.name, geom.index, body.group), geom.pose, geom.shape)
        self._objects = _PoseRows(present, self._capacity) if present else None

    def _end_objects(self, step: int) -> None:
        """The episode's objects leave the scene at its end (its camera frames too: the next may not render).

        The clears are logged at the end's step but only once another episode starts: the recording's last
        episode keeps its objects and frames, so that the viewer, which opens at the recording's end, shows how
        it ended rather than an empty scene."""
        assert self._rec is not None
        leaving: list[tuple[str, bool]] = []  # (entity, recursive)
        if self._objects is not None:
            if self._objects.n:
                self._send_poses(self._objects)
            leaving += [(body.entity, True) for body in self._objects.bodies]
            self._objects = None
        for camera, rows in self._frames.items():
            if rows.n:
                self._send_frames(camera)
            leaving.append((ent.camera_image_entity(camera), False))
        self._leaving = (step, leaving)

    def _clear_leaving(self) -> None:
        """The last episode's objects and frames cleared at its end, now that another episode starts."""
        assert self._rec is not None
        if self._leaving is None:
            return
        (step, leaving), self._leaving = self._leaving, None
        self._set_time(step)
        for entity, recursive in leaving:
            self._rec.log(entity, rr.Clear(recursive=recursive))

    def _bind_cameras(self, model: mujoco.MjModel) -> None:
        self._cameras = {name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name) for name in self._cameras}
        self._moving_cameras = [n for n, cam in self._cameras.items() if cam >= 0 and _camera_moves(model, cam)]

    def _add_camera(self, camera: str, model: mujoco.MjModel, image: np.ndarray) -> None:
        """A camera seen for the first time: its frustum (from the model's field of view) and a view of its own."""
        assert self._rec is not None
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        self._cameras[camera] = cam
        height, width = image.shape[:2]
        self._rec.log(ent.camera_image_entity(camera), rr.Pinhole(
            focal_length=_focal_length_px(model, cam, height), resolution=[width, height],
            camera_xyz=rr.ViewCoordinates.RUB, image_plane_distance=0.15), static=True)
        if cam >= 0 and _camera_moves(model, cam):
            self._moving_cameras.append(camera)
        self._contents.cameras.append(camera)
        self._update_layout()

    def _pose_cameras(self, data: mujoco.MjData) -> None:
        """Cameras that only a reset moves, posed at the episode's start (the moving ones every step)."""
        assert self._rec is not None
        for camera, cam in self._cameras.items():
            if cam >= 0 and camera not in self._moving_cameras:
                quat = np.empty(4)
                mujoco.mju_mat2Quat(quat, data.cam_xmat[cam])
                self._place(ent.camera_entity(camera), data.cam_xpos[cam], quat)

    def _place(self, entity: str, pos: np.ndarray, quat_wxyz: np.ndarray) -> None:
        """Log a pose that only resets change, when it changed (a chunk per episode and body adds up)."""
        assert self._rec is not None
        pose = np.concatenate([pos, quat_wxyz])
        last = self._placed.get(entity)
        if last is not None and np.allclose(last, pose, atol=1e-9):
            return
        self._placed[entity] = pose
        self._rec.log(entity, rr.Transform3D(translation=pose[:3], quaternion=rr.Quaternion(xyzw=pose[[4, 5, 6, 3]])))

    def _push_camera_poses(self, step: int, data: mujoco.MjData) -> None:
        ids = [self._cameras[c] for c in self._moving_cameras]
        if self._camera_poses is None or self._camera_poses.values.shape[1] != len(ids):
            if self._camera_poses is not None and self._camera_poses.n:
                self._send_camera_poses()
            self._camera_poses = _Rows((len(ids), 7), np.float64, self._capacity)
        row = self._camera_poses.push(step)
        for j, cam in enumerate(ids):
            row[j, :3] = data.cam_xpos[cam]
            mujoco.mju_mat2Quat(row[j, 3:], data.cam_xmat[cam])
        if self._camera_poses.full:
            self._send_camera_poses()

    def _send_poses(self, rows: _PoseRows) -> None:
        self._send_transform_columns(rows, [body.entity for body in rows.bodies])

    def _send_camera_poses(self) -> None:
        assert self._camera_poses is not None
        self._send_transform_columns(self._camera_poses, [ent.camera_entity(c) for c in self._moving_cameras])

    def _send_transform_columns(self, rows: _Rows, entities: Sequence[str]) -> None:
        """Buffered world poses (xyz + wxyz per entity and row) as Transform3D columns, one send per entity."""
        assert self._rec is not None
        steps, values = rows.take()
        times = self._times(steps)
        quats = values[:, :, [4, 5, 6, 3]]  # wxyz -> xyzw
        for j, entity in enumerate(entities[: values.shape[1]]):
            columns = rr.Transform3D.columns(translation=values[:, j, :3], quaternion=quats[:, j])
            self._rec.send_columns(entity, indexes=times, columns=columns)

    # -- internals: per-step series ---------------------------------------------------------------

    def _push_action(self, step: int, action: np.ndarray, names: tuple[str, ...]) -> None:
        count = int(np.size(action))
        names = tuple(names) if len(names) == count else tuple(f"a{i}" for i in range(count))
        if self._push_series(self._actions, step, action, names) and not self._contents.actions:
            self._contents.actions = True
            self._update_layout()

    def _push_state(self, step: int, state: np.ndarray, names: tuple[str, ...]) -> None:
        if self._push_series(self._state, step, state, tuple(names)) and not self._contents.robot_state:
            self._contents.robot_state = True
            self._update_layout()

    def _push_series(self, series: _Series, step: int, values: np.ndarray, names: tuple[str, ...]) -> bool:
        """A row of named values; a new set of names sends the old rows first. True when the names are new."""
        flat = np.asarray(values, dtype=np.float64).reshape(-1)
        renamed = series.rows is None or names != series.names
        if renamed:
            self._send_series(series)
            series.rows, series.names = _Rows(flat.shape, np.float64, self._capacity), names
            for name in names:
                self._name_series(series.entity_of(name), name)
        assert series.rows is not None
        series.rows.push(step)[:] = flat
        if series.rows.full:
            self._send_series(series)
        return renamed

    def _push_frame(self, camera: str, step: int, image: np.ndarray, model: mujoco.MjModel,
                    data: mujoco.MjData) -> None:
        rows = self._frames.get(camera)
        if rows is None or rows.values.shape[1:] != image.shape or rows.values.dtype != image.dtype:
            if rows is not None and rows.n:
                self._send_frames(camera)
            capacity = max(1, min(self._capacity, _IMAGE_BUFFER_BYTES // max(1, image.nbytes)))
            rows = self._frames[camera] = _Rows(image.shape, image.dtype, capacity)
            if camera not in self._contents.cameras:
                self._add_camera(camera, model, image)
                self._set_time(step)
                if self._cameras.get(camera, -1) >= 0 and camera not in self._moving_cameras:
                    self._set_time(step, episode=True)
                    self._pose_cameras(data)
                    self._set_time(step)
        rows.push(step)[...] = image
        if rows.full:
            self._send_frames(camera)

    def _flush(self) -> None:
        for rows in (self._steady, self._objects):
            if rows is not None and rows.n:
                self._send_poses(rows)
        if self._camera_poses is not None and self._camera_poses.n:
            self._send_camera_poses()
        self._send_series(self._actions)
        self._send_series(self._state)
        if self._scalars.n:
            self._send_scalars()
        for camera, rows in self._frames.items():
            if rows.n:
                self._send_frames(camera)

    def _send_series(self, series: _Series) -> None:
        if series.rows is not None and series.rows.n:
            self._send_scalar_columns(series.rows, [series.entity_of(n) for n in series.names])

    def _send_scalars(self) -> None:
        for entity in (ent.REWARD, ent.SUCCESS):
            self._name_series(entity, entity.rsplit("/", 1)[-1])
        self._send_scalar_columns(self._scalars, [ent.REWARD, ent.SUCCESS])

    def _send_scalar_columns(self, rows: _Rows, entities: Sequence[str]) -> None:
        """Column ``j`` of the buffered rows to ``entities[j]``, one send each."""
        assert self._rec is not None
        steps, values = rows.take()
        times = self._times(steps)
        for j, entity in enumerate(entities):
            self._rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=values[:, j]))

    def _send_frames(self, camera: str) -> None:
        assert self._rec is not None
        steps, frames = self._frames[camera].take()
        image_format = _image_format(frames.shape[1:], frames.dtype)
        raw = frames.reshape(len(steps), -1).view(np.uint8)  # the buffer is bytes, whatever the dtype
        columns = rr.Image.columns(buffer=raw, format=[image_format] * len(steps))
        self._rec.send_columns(ent.camera_image_entity(camera), indexes=self._times(steps), columns=columns)


@dataclass
class _Series:
    """Named per-step values (the actions, the robot's state): a series per name, sent together."""

    entity_of: Callable[[str], str]
    rows: _Rows | None = None
    names: tuple[str, ...] = ()


class _PoseRows(_Rows):
    """World poses (xyz + wxyz) of a fixed list of bodies, a row per step."""

    __slots__ = ("bodies", "ids")

    def __init__(self, bodies: Sequence[SceneBody], capacity: int) -> None:
        super().__init__((len(bodies), 7), np.float64, capacity)
        self.bodies = list(bodies)
        self.ids = np.asarray([b.body_id for b in bodies], dtype=np.int64)

    def push(self, step: int, data: mujoco.MjData | None = None) -> np.ndarray:  # type: ignore[override]
        row = super().push(step)
        if data is not None:
            row[:, :3] = data.xpos[self.ids]
            row[:, 3:] = data.xquat[self.ids]
        return row


def _focal_length_px(model: mujoco.MjModel, cam: int, height: int) -> float:
    """The camera's focal length in pixels of its frame, from MuJoCo's vertical field of view.

    Not ``rr.Pinhole(fov_y=...)``: given a field of view, rerun-sdk 0.41 replaces the resolution with a 1 x 1 image
    plane, so the viewer's camera panel showed one pixel of the frame, magnified, and the 3D view a frame 48 times
    its frustum."""
    fov_y = float(np.radians(model.cam_fovy[cam])) if cam >= 0 else float(np.radians(45.0))
    return 0.5 * height / float(np.tan(0.5 * fov_y))


def _camera_moves(model: mujoco.MjModel, cam: int) -> bool:
    """A camera on a body that a joint moves (a wrist camera), not one a reset places."""
    body = int(model.cam_bodyid[cam])
    while body > 0:
        if model.body_jntnum[body] > 0:
            return True
        body = int(model.body_parentid[body])
    return False


def _eye(data: mujoco.MjData, bodies: Sequence[SceneBody]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A default viewpoint on the robot and the objects (not the whole floor): in front, aside and above them."""
    points = np.array([data.xpos[b.body_id] for b in bodies if b.group != ent.FIXTURES] or [[0.0, 0.0, 0.0]])
    center = points.mean(axis=0)
    radius = max(0.5, float(np.max(np.linalg.norm(points - center, axis=1))))
    eye = center + radius * np.array([1.8, -1.8, 1.2])
    return tuple(float(v) for v in eye), tuple(float(v) for v in center)


def _describe(summary: Any) -> str:
    """The run's summary as ``key value`` pairs (numbers rounded), not a raw dict."""
    if not isinstance(summary, dict) or not summary:
        return "no summary"
    parts = []
    for key, value in summary.items():
        if key == "table_markdown":
            continue
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, (dict, list)):
            value = json.dumps(value, default=str)
            value = value if len(value) <= 120 else value[:117] + "..."
        parts.append(f"{key} {value}")
    return ", ".join(parts)


def _image_format(shape: tuple[int, ...], dtype: np.dtype) -> rr.components.ImageFormat:
    """HxW (grey), HxWx1, HxWx3 or HxWx4 arrays of any numeric dtype."""
    channels = shape[2] if len(shape) == 3 else 1
    return rr.components.ImageFormat(
        width=shape[1],
        height=shape[0],
        color_model=_COLOR_MODELS[channels],
        channel_datatype=ChannelDatatype.from_np_dtype(dtype),
    )
