"""Trace a run to ``run.trace_path`` as a Rerun recording: scene, poses, images, metrics, skills.

Per-step data is buffered in preallocated arrays and sent with ``send_columns`` when a buffer
fills and at run end: one ``rec.log`` of a Transform3D costs ~100 µs, while a ``send_columns``
costs ~100-200 µs per entity whatever its row count, so large buffers keep a step at a few µs.
Where everything goes is defined in :mod:`skillforge.tracing.entities`.

Example:
    pm = pluggy.PluginManager("skillforge")
    pm.add_hookspecs(skillforge.hookspecs)
    pm.register(RerunTracer(), name="rerun_tracer")
"""

from __future__ import annotations

import json
import uuid
from collections.abc import Sequence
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

_IMAGE_BUFFER_BYTES = 32 * 2**20  # per camera: bounds memory for large frames
_COLOR_MODELS = {1: "L", 3: "RGB", 4: "RGBA"}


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


def trace_blueprint(cameras: Sequence[str] = ()) -> rrb.Blueprint:
    """The default layout: the scene and cameras on the left, curves and the event log on the right."""
    scene: list[Any] = [rrb.Spatial3DView(origin=ent.WORLD, name="scene")]
    if cameras:
        views = [rrb.Spatial2DView(origin=ent.camera_entity(c), name=c) for c in cameras]
        scene.append(rrb.Grid(*views, name="cameras"))
    curves = [
        rrb.TimeSeriesView(origin=ent.METRICS, name="metrics"),
        rrb.TimeSeriesView(origin=ent.EPISODES, name="episodes"),
        rrb.TimeSeriesView(origin=ent.SKILLS, contents=f"{ent.SKILLS}/**/active", name="skills"),
        rrb.TextLogView(origin="/", contents=[f"{ent.EVENTS}/**", f"{ent.SKILLS}/**"], name="events"),
    ]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*scene), rrb.Vertical(*curves)), collapse_panels=True)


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
        self._recording = True  # skills before the first episode are traced too
        self._drawn: set[str] = set()  # bodies whose static geometry is in the file
        self._cameras: list[str] = []
        self._model: mujoco.MjModel | None = None
        self._bodies: tuple[str, ...] = ()
        self._body_ids = np.zeros(0, dtype=np.int64)
        self._pose_entities: list[str] = []
        self._poses: _Rows | None = None
        self._actions: _Rows | None = None
        self._scalars = _Rows((2,), np.float64, self._capacity)  # reward, success
        self._frames: dict[str, _Rows] = {}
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
        rec = rr.RecordingStream(ent.APPLICATION_ID, recording_id=f"{run.run_dir.name}-{uuid.uuid4().hex[:8]}")
        rec.save(run.trace_path, default_blueprint=trace_blueprint())
        rec.send_recording_name(run.run_dir.name)
        rec.send_property("skillforge", rr.AnyValues(config=json.dumps(run.config, default=str)))
        self._rec = rec

    @hookimpl
    def skillforge_run_end(self, run: RunContext, summary: dict[str, Any]) -> None:
        if self._rec is None:
            return
        self._flush()
        self._rec.log(ent.EVENTS, rr.TextLog(f"run end: {json.dumps(summary, default=str)}", level="INFO"))
        self.close()

    def close(self) -> None:
        """Send what is buffered, write the footer and close the file; a no-op when closed."""
        if self._rec is not None:
            self._flush()
            self._rec.flush()
            self._rec.disconnect()
            self._rec = None
        self._reset()

    # -- episodes ----------------------------------------------------------------------------

    @hookimpl
    def skillforge_episode_start(self, run: RunContext, event: EpisodeStart) -> None:
        if self._rec is None:
            return
        self._episode = event.episode
        self._recording = event.episode % self._every == 0
        if not self._recording:
            return
        self._bind_bodies(event.model, event.traced_bodies)
        self._draw_new_bodies(event.model, event.traced_bodies)
        self._set_time(event.global_step)
        self._rec.log(ent.EVENTS, rr.TextLog(f"episode {event.episode} start", level="INFO"))

    @hookimpl
    def skillforge_step(self, run: RunContext, record: StepRecord) -> None:
        if self._rec is None or not self._recording:
            return
        if record.model is not self._model or record.traced_bodies != self._bodies:
            self._bind_bodies(record.model, record.traced_bodies)
            self._draw_new_bodies(record.model, record.traced_bodies)
        step = record.global_step
        if self._poses is not None:
            row = self._poses.push(step)
            row[:, :3] = record.data.xpos[self._body_ids]
            row[:, 3:] = record.data.xquat[self._body_ids]  # wxyz; reordered once per send
            if self._poses.full:
                self._send_poses()
        self._push_action(step, record.action)
        row = self._scalars.push(step)
        row[0], row[1] = record.reward, float(record.success)
        if self._scalars.full:
            self._send_scalars()
        if self._images:
            for camera, image in record.images.items():
                self._push_frame(camera, step, image)

    @hookimpl
    def skillforge_episode_end(self, run: RunContext, event: EpisodeEnd) -> None:
        if self._rec is None or event.episode % self._every != 0:
            return
        self._set_time(event.global_step, episode=event.episode)
        verdict = "success" if event.success else "failure"
        self._rec.log(
            ent.EVENTS,
            rr.TextLog(
                f"episode {event.episode} end: {verdict}, return {event.episode_return:.4g}, "
                f"length {event.length}",
                level="INFO" if event.success else "WARN",
            ),
        )
        self._rec.log(ent.EPISODE_RETURN, rr.Scalars(float(event.episode_return)))
        self._rec.log(ent.EPISODE_LENGTH, rr.Scalars(float(event.length)))
        self._rec.log(ent.EPISODE_SUCCESS, rr.Scalars(float(event.success)))

    # -- skills ------------------------------------------------------------------------------

    @hookimpl
    def skillforge_skill_start(self, run: RunContext, event: SkillStart) -> None:
        if self._rec is None or not self._recording:
            return
        self._skill_starts[event.path] = event.global_step
        self._set_time(event.global_step)
        params = json.dumps(event.params, default=str)
        self._rec.log(
            ent.skill_entity(event.path),
            rr.TextLog(f"{event.skill} start {params}", level="INFO"),
            rr.AnyValues(event="start", skill=event.skill, path=event.path, params=params),
        )
        self._rec.log(ent.skill_active_entity(event.path), rr.Scalars(1.0))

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
            ),  # the episode is the row's `episode` timeline
        )
        self._rec.log(ent.skill_active_entity(event.path), rr.Scalars(0.0))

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

    # -- internals ---------------------------------------------------------------------------

    def _set_time(self, step: int, *, episode: int | None = None) -> None:
        assert self._rec is not None
        self._rec.set_time(ent.STEP_TIMELINE, sequence=step)
        self._rec.set_time(ent.EPISODE_TIMELINE, sequence=self._episode if episode is None else episode)

    def _bind_bodies(self, model: mujoco.MjModel, bodies: tuple[str, ...]) -> None:
        """Resolve body ids once per model/body set, not per step."""
        if self._poses is not None and self._poses.n:
            self._send_poses()
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in bodies]
        if -1 in ids:
            missing = bodies[ids.index(-1)]
            raise SceneError(f"traced body {missing!r} is not in the model; list only existing bodies in traced_bodies")
        self._model, self._bodies = model, tuple(bodies)
        self._body_ids = np.asarray(ids, dtype=np.int64)
        self._pose_entities = [ent.body_entity(name) for name in bodies]
        self._poses = _Rows((len(ids), 7), np.float64, self._capacity) if ids else None

    def _draw_new_bodies(self, model: mujoco.MjModel, bodies: tuple[str, ...]) -> None:
        """Log each body's geometry once, as static data under its (moving) body entity."""
        assert self._rec is not None
        for name in bodies:
            if name in self._drawn:
                continue
            self._drawn.add(name)
            for geom in body_geoms(model, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)):
                entity = ent.geom_entity(name, geom.index)
                self._rec.log(entity, geom.pose, geom.shape, static=True)

    def _push_action(self, step: int, action: np.ndarray) -> None:
        flat = np.asarray(action, dtype=np.float64).reshape(-1)
        if self._actions is None or self._actions.values.shape[1] != flat.shape[0]:
            if self._actions is not None and self._actions.n:
                self._send_actions()
            self._actions = _Rows(flat.shape, np.float64, self._capacity)
        self._actions.push(step)[:] = flat
        if self._actions.full:
            self._send_actions()

    def _push_frame(self, camera: str, step: int, image: np.ndarray) -> None:
        rows = self._frames.get(camera)
        if rows is None or rows.values.shape[1:] != image.shape or rows.values.dtype != image.dtype:
            if rows is not None and rows.n:
                self._send_frames(camera)
            capacity = max(1, min(self._capacity, _IMAGE_BUFFER_BYTES // max(1, image.nbytes)))
            rows = self._frames[camera] = _Rows(image.shape, image.dtype, capacity)
            if camera not in self._cameras:
                self._cameras.append(camera)
                assert self._rec is not None
                self._rec.send_blueprint(trace_blueprint(self._cameras), make_active=True, make_default=True)
        rows.push(step)[...] = image
        if rows.full:
            self._send_frames(camera)

    def _flush(self) -> None:
        if self._poses is not None and self._poses.n:
            self._send_poses()
        if self._actions is not None and self._actions.n:
            self._send_actions()
        if self._scalars.n:
            self._send_scalars()
        for camera, rows in self._frames.items():
            if rows.n:
                self._send_frames(camera)

    def _send_poses(self) -> None:
        assert self._rec is not None and self._poses is not None
        steps, values = self._poses.take()
        times = [rr.TimeColumn(ent.STEP_TIMELINE, sequence=steps)]
        quats = values[:, :, [4, 5, 6, 3]]  # wxyz -> xyzw
        for j, entity in enumerate(self._pose_entities):
            columns = rr.Transform3D.columns(translation=values[:, j, :3], quaternion=quats[:, j])
            self._rec.send_columns(entity, indexes=times, columns=columns)

    def _send_actions(self) -> None:
        assert self._rec is not None and self._actions is not None
        steps, values = self._actions.take()
        times = [rr.TimeColumn(ent.STEP_TIMELINE, sequence=steps)]
        for i in range(values.shape[1]):
            columns = rr.Scalars.columns(scalars=values[:, i])
            self._rec.send_columns(ent.action_entity(i), indexes=times, columns=columns)

    def _send_scalars(self) -> None:
        assert self._rec is not None
        steps, values = self._scalars.take()
        times = [rr.TimeColumn(ent.STEP_TIMELINE, sequence=steps)]
        for j, entity in enumerate((ent.REWARD, ent.SUCCESS)):
            self._rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=values[:, j]))

    def _send_frames(self, camera: str) -> None:
        assert self._rec is not None
        steps, frames = self._frames[camera].take()
        image_format = _image_format(frames.shape[1:], frames.dtype)
        raw = frames.reshape(len(steps), -1).view(np.uint8)  # the buffer is bytes, whatever the dtype
        columns = rr.Image.columns(buffer=raw, format=[image_format] * len(steps))
        times = [rr.TimeColumn(ent.STEP_TIMELINE, sequence=steps)]
        self._rec.send_columns(ent.camera_entity(camera), indexes=times, columns=columns)


def _image_format(shape: tuple[int, ...], dtype: np.dtype) -> rr.components.ImageFormat:
    """HxW (grey), HxWx1, HxWx3 or HxWx4 arrays of any numeric dtype."""
    channels = shape[2] if len(shape) == 3 else 1
    return rr.components.ImageFormat(
        width=shape[1],
        height=shape[0],
        color_model=_COLOR_MODELS[channels],
        channel_datatype=ChannelDatatype.from_np_dtype(dtype),
    )
