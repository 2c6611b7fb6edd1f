"""The Rerun tracer records what a run did: scene geometry, body poses, images, metrics, episodes, skills.

The scene is grouped (world/robot, world/objects, world/fixtures, world/cameras); objects exist only during their
episode; nothing is logged on a timeline where it would be drawn wrong."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader
from trace_scene import SCENE_XML, TRACED, make_run, simulate

from skillforge.errors import ConfigError
from skillforge.tracing import entities as ent
from skillforge.tracing.entities import body_entity, geom_entity
from skillforge.tracing.reader import read_entity, read_images, read_scalars, read_transforms, summarize
from skillforge.tracing.rerun_tracer import RerunTracer, _focal_length_px


def _texts(path, entity: str) -> list[str]:
    return [row["TextLog:text"][0] for row in read_entity(path, entity) if row.get("TextLog:text")]


def test_body_transforms_equal_the_simulated_poses(tmp_path):
    """Robot links and objects every step; a fixture nothing moves (world, base) where the reset put it, once."""
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=2, steps=8)
    for body in TRACED:
        steps, translations, quats_xyzw = read_transforms(run.trace_path, body)
        expected = truth.poses[body]
        assert steps.tolist() == (sorted(expected) if body in ("robot/link1", "tool", "object") else [0]), body
        np.testing.assert_allclose(translations, [expected[s][0] for s in steps], atol=1e-6)
        np.testing.assert_allclose(quats_xyzw, [expected[s][1][[1, 2, 3, 0]] for s in steps], atol=1e-6)
    _, object_path, _ = read_transforms(run.trace_path, "object")
    assert object_path[0, 2] - object_path[7, 2] > 1e-3  # the free box really fell


def test_the_scene_is_grouped_into_robot_objects_and_fixtures(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2)
    assert body_entity("robot/link1", ent.ROBOT) == "world/robot/link1"
    for body, group in (("robot/link1", ent.ROBOT), ("tool", ent.ROBOT), ("object", ent.OBJECTS),
                        ("base", ent.FIXTURES), ("world", ent.FIXTURES)):
        assert read_entity(run.trace_path, body_entity(body, group)), body
    coordinates = read_entity(run.trace_path, ent.WORLD)
    assert coordinates and coordinates[0]["_static"]  # z up, for the 3D view


def test_geometry_of_fixtures_is_static_of_the_robot_logged_once_and_of_objects_per_episode(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=2, steps=2)
    model = mujoco.MjModel.from_xml_string(SCENE_XML)

    box = read_entity(run.trace_path, geom_entity("base", 0))
    assert len(box) == 1 and box[0]["_static"]  # two episodes, one copy, on every timeline
    np.testing.assert_allclose(box[0]["Boxes3D:half_sizes"][0], [0.1, 0.05, 0.02], rtol=1e-6)
    assert box[0]["Boxes3D:colors"][0] == 0xFF0000FF  # red, opaque, as RGBA8
    assert read_entity(run.trace_path, geom_entity("base", 1))[0]["Cylinders3D:radii"] == [pytest.approx(0.03)]

    capsule = read_entity(run.trace_path, geom_entity("robot/link1", 0, ent.ROBOT))
    assert len(capsule) == 1 and not capsule[0]["_static"] and capsule[0]["step"] == 0
    assert ent.EPISODE_TIMELINE not in capsule[0]  # the robot is posed on the step timeline only
    assert capsule[0]["Capsules3D:lengths"] == [pytest.approx(0.2)]
    np.testing.assert_allclose(capsule[0]["Transform3D:translation"][0], [0, 0, 0.1], atol=1e-7)
    assert read_entity(run.trace_path, geom_entity("robot/link1", 1, ent.ROBOT)) == []  # group 3: hidden

    mesh = read_entity(run.trace_path, geom_entity("tool", 0, ent.ROBOT))[0]
    assert len(mesh["Mesh3D:vertex_positions"]) == model.mesh_vertnum[0]
    assert len(mesh["Mesh3D:triangle_indices"]) == model.mesh_facenum[0]
    assert "Ellipsoids3D:half_sizes" in read_entity(run.trace_path, geom_entity("tool", 1, ent.ROBOT))[0]

    plane = read_entity(run.trace_path, geom_entity("world", 0))[0]
    np.testing.assert_allclose(plane["Boxes3D:half_sizes"][0], [1, 1, 1e-3], rtol=1e-6)


def test_an_object_exists_only_during_its_episode(tmp_path):
    """Drawn at its episode's start, cleared at its end: no frozen copy of an old episode, none before its own.
    The recording's last episode keeps its object and camera frame: the viewer opens at the recording's end."""
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=3, steps=3, cameras={"front": ((8, 8, 3), np.uint8)})
    shapes = [r for r in read_entity(run.trace_path, geom_entity("object", 0, ent.OBJECTS)) if r.get("Boxes3D:half_sizes")]
    assert [r["step"] for r in shapes] == [0, 3, 6] and not any(r["_static"] for r in shapes)
    clears = [r["step"] for r in read_entity(run.trace_path, body_entity("object", ent.OBJECTS))
              if r.get("Clear:is_recursive")]
    assert clears == [3, 6]  # each episode's end but the last
    frame_clears = [r["step"] for r in read_entity(run.trace_path, ent.camera_image_entity("front"))
                    if "Clear:is_recursive" in r]
    assert frame_clears == [3, 6]
    steps, _, _ = read_transforms(run.trace_path, "object")
    assert steps.tolist() == list(range(9))  # posed inside its episodes only


def test_attached_body_names_are_kept_for_the_reader(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2)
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


def test_a_cameras_pinhole_is_in_pixels_of_its_frame(tmp_path):
    """The viewer's camera panel spans the frame's pixels (rr.Pinhole(fov_y=...) made it a 1 x 1 plane, so the panel
    showed one pixel, magnified), and the focal length gives MuJoCo's vertical field of view."""
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2, cameras={"front": ((48, 64, 3), np.uint8)})
    pinhole = next(r for r in read_entity(run.trace_path, ent.camera_image_entity("front")) if "Pinhole:resolution" in r)
    assert pinhole["Pinhole:resolution"] == [[64.0, 48.0]]
    matrix = np.asarray(pinhole["Pinhole:image_from_camera"][0]).reshape(3, 3).T  # stored column-major
    assert matrix[0, 2] == 32 and matrix[1, 2] == 24  # the principal point at the frame's centre
    assert np.degrees(2 * np.arctan(24 / matrix[1, 1])) == pytest.approx(45.0, abs=1e-4)  # no such camera: 45°
    model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><camera name="c" fovy="60"/></worldbody></mujoco>')
    assert _focal_length_px(model, 0, 48) == pytest.approx(24 / np.tan(np.radians(30)))


def test_images_off_records_no_camera(tmp_path):
    run = make_run(tmp_path, RerunTracer(), images=False)
    simulate(run, episodes=1, steps=3)
    assert summarize(run.trace_path)["cameras"] == []
    assert read_images(run.trace_path, "front")[0].size == 0


def test_actions_rewards_and_success_are_recorded_per_step(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=2, steps=4)
    for i in range(2):
        steps, values = read_scalars(run.trace_path, ent.action_entity(f"a{i}"))
        np.testing.assert_allclose(values, [truth.actions[s][i] for s in steps])
    steps, rewards = read_scalars(run.trace_path, "metrics/reward")
    assert steps.tolist() == list(range(8))
    np.testing.assert_allclose(rewards, [truth.rewards[s] for s in steps])
    _, success = read_scalars(run.trace_path, "metrics/success")
    assert success.tolist() == [0, 0, 0, 1, 0, 0, 0, 0]  # episode 0 succeeds on its last step
    assert read_entity(run.trace_path, ent.action_entity("a0"))[0]["SeriesLines:names"] == ["a0"]  # named


def test_episode_boundaries_are_events_and_episode_scalars(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    truth = simulate(run, episodes=3, steps=4)
    texts = _texts(run.trace_path, "events")
    assert texts[0] == "episode 0 start"
    assert any(t.startswith("episode 1 end: failure") for t in texts)
    assert texts[-1].startswith("run end: status completed")
    episodes, returns = read_scalars(run.trace_path, "episodes/return", timeline="episode")
    assert episodes.tolist() == [0, 1, 2]
    np.testing.assert_allclose(returns, [truth.returns[e] for e in episodes])
    assert read_scalars(run.trace_path, "episodes/length", timeline="episode")[1].tolist() == [4, 4, 4]
    assert read_scalars(run.trace_path, "episodes/success", timeline="episode")[1].tolist() == [1, 0, 1]
    assert read_scalars(run.trace_path, "episodes/success")[0].tolist() == [4, 8, 12]  # on the step timeline too


def test_per_step_and_per_episode_success_agree(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=4, steps=3)
    steps, per_step = read_scalars(run.trace_path, "metrics/success")
    ends, per_episode = read_scalars(run.trace_path, "episodes/success")
    assert [per_step[steps.tolist().index(end - 1)] for end in ends] == per_episode.tolist()


def test_skill_spans_have_text_and_a_bar_at_their_depth(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=2, steps=6, skills=True)
    texts = _texts(run.trace_path, "skills/ep0/sequence/1/grasp")
    assert 'grasp start {"speed": 0.5}' in texts
    assert "grasp failure (object slipped) after 2 steps" in texts
    steps, depth = read_scalars(run.trace_path, "spans/ep0/sequence/1/grasp")
    assert depth.tolist() == [-2, -2, -2, -2] and steps.tolist() == [4, 6, 10, 12]
    style = [r for r in read_entity(run.trace_path, "spans/ep0/sequence/1/grasp") if r.get("SeriesLines:names")]
    assert style[-1]["SeriesLines:names"] == ["grasp: failure (object slipped)"]  # the last episode's outcome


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
    assert [r.application_id for r in reader.recordings()] == [ent.application_id(tmp_path.name)]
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


def _layouts(path) -> list[set[tuple[str, str]]]:
    reader = RrdReader(path)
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
    return layouts


def test_blueprint_gains_a_view_per_camera_once_cameras_appear(tmp_path):
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=1, steps=2, cameras={"front": ((8, 8, 3), np.uint8), "wrist": ((8, 8, 3), np.uint8)})
    final = max(_layouts(run.trace_path), key=len)  # each layout sent is a store; the last is the fullest
    assert {("3D", "world"), ("TimeSeries", "metrics/reward"), ("TimeSeries", "metrics/actions"), ("TextLog", "/"),
            ("2D", "world/cameras/front/image"), ("2D", "world/cameras/wrist/image")} <= final


def test_every_view_of_the_layout_shows_something_the_recording_holds(tmp_path):
    """A view whose origin matches no entity is an empty panel (the old skills/**/active filter was one)."""
    run = make_run(tmp_path, RerunTracer())
    simulate(run, episodes=2, steps=4, skills=True, cameras={"front": ((8, 8, 3), np.uint8)})
    entities = {ent.relative(str(chunk.entity_path)) for chunk in RrdReader(run.trace_path).stream()}
    final = max(_layouts(run.trace_path), key=len)
    assert ("TimeSeries", "spans") in final
    for _kind, origin in final:
        root = origin.strip("/")
        assert not root or any(e == root or e.startswith(root + "/") for e in entities), origin
