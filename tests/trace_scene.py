"""A tiny real MuJoCo scene and a driver that runs it through the tracing hooks (shared by trace tests)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pluggy

from skillforge import hookspecs
from skillforge.hooks import Hooks
from skillforge.runs import RunContext, TraceConfig
from skillforge.tracing.events import EpisodeEnd, EpisodeStart, SkillEnd, SkillStart, StepRecord
from skillforge.tracing.rerun_tracer import RerunTracer

# A ground plane, an arm-like chain with an attach-style name, and a free box falling onto it.
SCENE_XML = """
<mujoco>
  <asset><mesh name="wedge" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="base" pos="0 0 0.1">
      <geom type="box" size="0.1 0.05 0.02" rgba="1 0 0 1"/>
      <geom type="cylinder" size="0.03 0.05" pos="0 0 0.05"/>
      <body name="robot/link1" pos="0 0 0.1">
        <joint name="j1" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom type="capsule" size="0.02 0.1" pos="0 0 0.1" rgba="0 1 0 1"/>
        <geom type="sphere" size="0.03" pos="0 0 0.2" group="3"/>
        <body name="tool" pos="0 0 0.2">
          <joint name="j2" type="hinge" axis="1 0 0" damping="0.1"/>
          <geom type="mesh" mesh="wedge" rgba="0 0 1 1"/>
          <geom type="ellipsoid" size="0.02 0.03 0.04" pos="0 0 0.05"/>
        </body>
      </body>
    </body>
    <body name="object" pos="0.3 0 0.3" euler="10 20 30">
      <freejoint/>
      <geom type="box" size="0.03 0.03 0.03"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" gear="1"/>
    <motor joint="j2" gear="1"/>
  </actuator>
</mujoco>
"""
TRACED = ("world", "base", "robot/link1", "tool", "object")
IMAGE_SHAPE = (48, 48, 3)


@dataclass
class Truth:
    """What was simulated, indexed by global step, to compare the trace against."""

    poses: dict[str, dict[int, tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)  # pos, wxyz
    actions: dict[int, np.ndarray] = field(default_factory=dict)
    rewards: dict[int, float] = field(default_factory=dict)
    images: dict[str, dict[int, np.ndarray]] = field(default_factory=dict)
    returns: dict[int, float] = field(default_factory=dict)
    successes: dict[int, bool] = field(default_factory=dict)


def plugin_manager(tracer: RerunTracer) -> pluggy.PluginManager:
    pm = pluggy.PluginManager("skillforge")
    pm.add_hookspecs(hookspecs)
    pm.register(tracer, name="rerun_tracer")
    return pm


def make_run(tmp_path: Path, tracer: RerunTracer, **trace: Any) -> RunContext:
    run_dir = tmp_path / "run"
    run_dir.mkdir(exist_ok=True)
    return RunContext(
        run_dir=run_dir, config={"task": "trace-test"}, trace=TraceConfig(**trace), hooks=Hooks(plugin_manager(tracer))
    )


def frame(step: int, shape: tuple[int, ...] = IMAGE_SHAPE, dtype: Any = np.uint8) -> np.ndarray:
    """A distinct, deterministic frame per step (camera content is irrelevant to the tracer)."""
    rng = np.random.default_rng(step)
    if np.dtype(dtype).kind == "f":
        return rng.random(shape).astype(dtype)
    return rng.integers(0, 256, size=shape, dtype=dtype)


def simulate(
    run: RunContext,
    *,
    episodes: int = 2,
    steps: int = 8,
    cameras: dict[str, tuple[tuple[int, ...], Any]] | None = None,
    skills: bool = False,
) -> Truth:
    """Run ``episodes`` real episodes of the scene, emitting every tracing hook as the env would.

    Episode ``e`` succeeds when ``e`` is even; the reward of a step is ``0.1 * step + e``.
    """
    cameras = {"front": (IMAGE_SHAPE, np.uint8)} if cameras is None else cameras
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    data = mujoco.MjData(model)
    truth = Truth()
    global_step = 0
    run.hooks.run_start(run)
    for episode in range(episodes):
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        run.hooks.episode_start(run, EpisodeStart(
            episode=episode, global_step=global_step, model=model, data=data, traced_bodies=TRACED))
        if skills:
            _emit_skill_start(run, "reach", "ep0/sequence/0/reach", global_step)
        episode_return = 0.0
        for step in range(steps):
            action = np.array([np.sin(0.3 * global_step), 0.5 * np.cos(0.2 * global_step)])
            data.ctrl[:] = action
            for _ in range(5):
                mujoco.mj_step(model, data)
            reward = 0.1 * step + episode
            images = {name: frame(global_step, shape, dtype) for name, (shape, dtype) in cameras.items()}
            success = episode % 2 == 0 and step == steps - 1
            run.hooks.step(run, StepRecord(
                episode=episode, step=step, global_step=global_step, model=model, data=data,
                traced_bodies=TRACED, action=action, reward=reward, success=success,
                terminated=success, truncated=step == steps - 1 and not success, images=images))
            for body in TRACED:
                b = model.body(body).id
                truth.poses.setdefault(body, {})[global_step] = (data.xpos[b].copy(), data.xquat[b].copy())
            truth.actions[global_step] = action
            truth.rewards[global_step] = reward
            for name, image in images.items():
                truth.images.setdefault(name, {})[global_step] = image
            episode_return += reward
            global_step += 1
            if skills and step == steps // 2:
                _emit_skill_end(run, "reach", "ep0/sequence/0/reach", global_step, steps // 2 + 1, "success", "")
                _emit_skill_start(run, "grasp", "ep0/sequence/1/grasp", global_step)
        if skills:
            outcome, reason = ("success", "") if episode % 2 == 0 else ("failure", "object slipped")
            _emit_skill_end(run, "grasp", "ep0/sequence/1/grasp", global_step, steps - steps // 2 - 1, outcome, reason)
        truth.returns[episode], truth.successes[episode] = episode_return, episode % 2 == 0
        run.hooks.episode_end(run, EpisodeEnd(
            episode=episode, global_step=global_step, episode_return=episode_return, length=steps,
            success=episode % 2 == 0))
    run.hooks.run_end(run, {"status": "completed"})
    return truth


def _emit_skill_start(run: RunContext, skill: str, path: str, global_step: int) -> None:
    run.hooks.skill_start(run, SkillStart(skill=skill, path=path, global_step=global_step, params={"speed": 0.5}))


def _emit_skill_end(
    run: RunContext, skill: str, path: str, global_step: int, steps: int, outcome: str, reason: str
) -> None:
    run.hooks.skill_end(run, SkillEnd(
        skill=skill, path=path, global_step=global_step, outcome=outcome, reason=reason,
        duration_steps=steps, duration_s=steps * 0.01))
