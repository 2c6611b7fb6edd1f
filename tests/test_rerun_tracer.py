"""The Rerun tracer records what a run did: scene geometry, body poses, images, metrics, episodes, skills."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader
from trace_scene import SCENE_XML, TRACED, make_run, simulate

from skillforge.errors import ConfigError
from skillforge.tracing.entities import body_entity, geom_entity
from skillforge.tracing.reader import read_entity, read_images, read_scalars, read_transforms, summarize
from skillforge.tracing.rerun_tracer import RerunTracer


def _texts(path, entity: str) -> list[str]:
    return [row["TextLog:text"][0] for row in read_entity(path, entity) if row.get("TextLog:text")]


def test_body_transforms_equal_the_simulated_poses(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=2, steps=8)
    for body in TRACED:
        steps, translations, quats_xyzw = read_transforms(run.trace_path, body)
        expected = truth.poses[body]
        assert steps.tolist() == sorted(expected)
        np.testing.assert_allclose(translations, [expected[s][0] for s in steps], atol=1e-6)
        np.testing.assert_allclose(quats_xyzw, [expected[s][1][[1, 2, 3, 0]] for s in steps], atol=1e-6)
    _, object_path, _ = read_transforms(run.trace_path, "object")
    assert object_path[0, 2] - object_path[7, 2] > 1e-3  # the free box really fell


def test_geometry_is_logged_once_per_body_as_static_shapes(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=2, steps=2)
    model = mujoco.MjModel.from_xml_string(SCENE_XML)

    box = read_entity(run.trace_path, geom_entity("base", 0))
    assert len(box) == 1 and box[0]["_static"]  # two episodes, one copy
    np.testing.assert_allclose(box[0]["Boxes3D:half_sizes"][0], [0.1, 0.05, 0.02], rtol=1e-6)
    assert box[0]["Boxes3D:colors"][0] == 0xFF0000FF  # red, opaque, as RGBA8
    assert read_entity(run.trace_path, geom_entity("base", 1))[0]["Cylinders3D:radii"] == [pytest.approx(0.03)]

    capsule = read_entity(run.trace_path, geom_entity("robot/link1", 0))[0]
    assert capsule["Capsules3D:lengths"] == [pytest.approx(0.2)]
    np.testing.assert_allclose(capsule["Transform3D:translation"][0], [0, 0, 0.1], atol=1e-7)
    assert read_entity(run.trace_path, geom_entity("robot/link1", 1)) == []  # group 3: hidden, not drawn

    mesh = read_entity(run.trace_path, geom_entity("tool", 0))[0]
    assert len(mesh["Mesh3D:vertex_positions"]) == model.mesh_vertnum[0]
    assert len(mesh["Mesh3D:triangle_indices"]) == model.mesh_facenum[0]
    assert "Ellipsoids3D:half_sizes" in read_entity(run.trace_path, geom_entity("tool", 1))[0]

    plane = read_entity(run.trace_path, geom_entity("world", 0))[0]
    np.testing.assert_allclose(plane["Boxes3D:half_sizes"][0], [1, 1, 1e-3], rtol=1e-6)


def test_attached_body_names_keep_their_slash_in_one_entity_part(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2)
    assert body_entity("robot/link1") == "world/robot\\/link1"
    assert "robot/link1" in summarize(run.trace_path)["bodies"]


def test_images_are_recorded_per_step_with_their_shape_and_dtype(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    cameras = {"front": ((48, 48, 3), np.uint8), "depth": ((12, 16), np.float32)}
    truth = simulate(run, episodes=1, steps=5, cameras=cameras)
    for camera in cameras:
        steps, frames = read_images(run.trace_path, camera)
        assert steps.tolist() == list(range(5))
        for step, image in zip(steps, frames, strict=True):
            assert image.shape == cameras[camera][0] and image.dtype == cameras[camera][1]
            np.testing.assert_array_equal(image, truth.images[camera][step])


def test_images_off_records_no_camera(tmp_path):
    run = make_run(tmp_path, RerunTracer(), images=False)
    simulate(run, episodes=1, steps=3)
    assert summarize(run.trace_path)["cameras"] == []
    assert read_images(run.trace_path, "front")[0].size == 0


def test_actions_rewards_and_success_are_recorded_per_step(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=2, steps=4)
    for i in range(2):
        steps, values = read_scalars(run.trace_path, f"metrics/action/{i}")
        np.testing.assert_allclose(values, [truth.actions[s][i] for s in steps])
    steps, rewards = read_scalars(run.trace_path, "metrics/reward")
    assert steps.tolist() == list(range(8))
    np.testing.assert_allclose(rewards, [truth.rewards[s] for s in steps])
    _, success = read_scalars(run.trace_path, "metrics/success")
    assert success.tolist() == [0, 0, 0, 1, 0, 0, 0, 0]  # episode 0 succeeds on its last step


def test_episode_boundaries_are_events_and_episode_scalars(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=3, steps=4)
    texts = _texts(run.trace_path, "events")
    assert texts[0] == "episode 0 start"
    assert any(t.startswith("episode 1 end: failure") for t in texts)
    episodes, returns = read_scalars(run.trace_path, "episodes/return", timeline="episode")
    assert episodes.tolist() == [0, 1, 2]
    np.testing.assert_allclose(returns, [truth.returns[e] for e in episodes])
    assert read_scalars(run.trace_path, "episodes/length", timeline="episode")[1].tolist() == [4, 4, 4]
    assert read_scalars(run.trace_path, "episodes/success", timeline="episode")[1].tolist() == [1, 0, 1]


def test_skill_spans_have_text_and_an_active_signal(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=2, steps=6, skills=True)
    texts = _texts(run.trace_path, "skills/0/seq/1")
    assert 'grasp start {"speed": 0.5}' in texts
    assert "grasp failure (object slipped) after 2 steps" in texts
    steps, active = read_scalars(run.trace_path, "skills/0/seq/1/active")
    assert active.tolist() == [1, 0, 1, 0] and steps.tolist() == [4, 6, 10, 12]


def test_small_buffers_flush_as_they_fill_without_losing_rows(tmp_path):
    run = make_run(tmp_path, RerunTracer(buffer_steps=3))
    truth = simulate(run, episodes=2, steps=7)
    steps, translations, _ = read_transforms(run.trace_path, "object")
    assert steps.tolist() == list(range(14))
    np.testing.assert_allclose(translations, [truth.poses["object"][s][0] for s in steps], atol=1e-6)
    image_steps, frames = read_images(run.trace_path, "front")
    assert image_steps.tolist() == list(range(14))
    np.testing.assert_array_equal(frames[13], truth.images["front"][13])


def test_file_is_complete_with_a_blueprint_after_run_end(tmp_path):
    tracer = RerunTracer()
    run = make_run(tmp_path, tracer)
    simulate(run, episodes=1, steps=2)
    assert not tracer.is_open
    reader = RrdReader(run.trace_path)
    assert len(reader.store()) > 0  # store() needs the footer written on close
    assert [r.application_id for r in reader.recordings()] == ["skillforge"]
    assert reader.blueprints()


def test_disabled_trace_writes_nothing(tmp_path):
    tracer = RerunTracer()
    run = make_run(tmp_path, tracer, enabled=False)
    simulate(run, episodes=1, steps=2)
    assert not run.trace_path.exists() and not tracer.is_open


def test_every_below_one_is_a_config_error(tmp_path):
    run = make_run(tmp_path, RerunTracer(), every=0)
    with pytest.raises(ConfigError, match="trace.every=0"):
        run.hooks.run_start(run)


def test_blueprint_gains_a_view_per_camera_once_cameras_appear(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2, cameras={"front": ((8, 8, 3), np.uint8), "wrist": ((8, 8, 3), np.uint8)})
    reader = RrdReader(run.trace_path)
    layouts = []
    for store in reader.blueprints():
        views = set()
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            if "ViewBlueprint:space_origin" in batch.schema.names:
                kinds = batch.column("ViewBlueprint:class_identifier").to_pylist()
                origins = batch.column("ViewBlueprint:space_origin").to_pylist()
                views.update((k[0], o[0]) for k, o in zip(kinds, origins, strict=True))
        layouts.append(views)
    expected = {("3D", "world"), ("TimeSeries", "metrics"), ("TimeSeries", "episodes"), ("TextLog", "/")}
    assert all(expected <= views for views in layouts)
    assert any({("2D", "cameras/front"), ("2D", "cameras/wrist")} <= views for views in layouts)
