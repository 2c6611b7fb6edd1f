"""The grasp task: spaces, honest lifts, reset options, determinism, both action modes, the end-to-end run."""

import json
import math
import warnings

import gymnasium
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import skillforge
from skillforge.cli import main
from skillforge.config import compose
from skillforge.env import GRIPPER_TICK_STEPS
from skillforge.env_factory import build_env
from skillforge.plugin_manager import load_plugins
from skillforge.tasks.grasp.expert import choose_grasp, scripted_grasp
from skillforge.tasks.grasp.objects import SELECTION_TOOLS
from skillforge.tasks.grasp.scene import PARKED_GROUP

TOOLS = ("hammer", "pipe", "scissors", "clamp", "rebar", "cordless_drill")


def make_env(*overrides: str):
    registry = load_plugins().registry
    return build_env(compose(registry, ["task=grasp", "learner=scripted", *overrides]))


@pytest.fixture(scope="module")
def env():
    env = make_env()
    yield env
    env.close()


@pytest.fixture(scope="module")
def select_env():
    env = make_env("task.objects=tools_select", "task.objects.count=1")
    yield env
    env.close()


@pytest.fixture(scope="module")
def tools_env():
    env = make_env("task.objects=tools", "task.objects.distractors=4")
    yield env
    env.close()


def test_env_passes_gymnasium_check_env_and_its_spaces(env):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # check_env's notes on the float32 bounds it approves of
        check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs["image"].shape == (48, 48, 3) and obs["image"].dtype == np.uint8
    assert obs["proprio"].shape == (7,) and obs["proprio"].dtype == np.float32
    assert obs["privileged"].shape == (5 * 7,) and obs["privileged"].dtype == np.float32
    assert env.action_space.shape == (3,) and env.observation_space.contains(obs)
    assert len(info["objects"]) == 5
    assert obs["proprio"][5] == pytest.approx(1.0, abs=0.02)  # the gripper starts open
    assert obs["proprio"][6] == 0.0  # no step used yet
    assert 0.25 < obs["proprio"][2] < 0.32  # the TCP starts ~0.30 m above the tray floor


def test_grasp_is_a_gymnasium_env_id_with_its_defaults():
    env = gymnasium.make("skillforge/Grasp-v0")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and env.action_space.shape == (3,)
    assert env.unwrapped.reward_fn.__class__.__name__ == "SparseSuccess" and env.unwrapped.config.max_steps == 20
    env.close()


def test_four_cameras_give_four_different_views_stacked_on_the_channels():
    env = make_env("task.cameras.count=4", "task.cameras.image_size=32")
    obs, _ = env.reset(seed=1)
    assert obs["image"].shape == (32, 32, 12) and env.observation_space.contains(obs)
    views = [obs["image"][:, :, 3 * k:3 * k + 3].astype(int) for k in range(4)]
    assert all(np.abs(views[0] - v).mean() > 5 for v in views[1:])
    env.close()


def test_random_policy_episodes_end_with_one_grasp_within_max_steps(env):
    rng = np.random.default_rng(0)
    env.reset(seed=2)
    for _ in range(4):
        obs, _ = env.reset()
        for step in range(1, env.config.max_steps + 1):
            obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 3))
            assert env.observation_space.contains(obs)
            if terminated or truncated:
                break
        assert terminated and not truncated and step <= env.config.max_steps
        assert info["quantities"]["attempted"] and reward == float(info["success"])


@pytest.mark.parametrize("overrides", [(), ("task.max_steps=4",)])
def test_steps_until_close_counts_down_to_the_step_whose_end_closes_the_jaw(overrides):
    """The bottom of the descent, or the last step when that comes first (benchmarks/grasp_errors.py uses it)."""
    env = make_env("task.objects.count=1", "task.cameras.render=false", *overrides)
    env.reset(seed=0)
    counts = []
    while True:
        counts.append(env.steps_until_close())
        _, _, terminated, truncated, _ = env.step(np.zeros(3))
        if terminated or truncated:
            break
    assert terminated and counts == list(range(len(counts), 0, -1))
    assert len(counts) == (4 if overrides else counts[0]) and counts[0] <= env.config.max_steps
    env.close()
    free = make_env("task.objects.count=1", "task.cameras.render=false", "task.actions.auto_descend=false")
    free.reset(seed=0)
    assert free.steps_until_close() is None
    free.close()


@pytest.mark.parametrize("tool", TOOLS)
def test_scripted_grasp_lifts_each_test_tool_and_holds_it(tools_env, tool):
    tools_env.reset(seed=3, options={"objects": [tool], "distractors": 0})
    info = scripted_grasp(tools_env)
    q = info["quantities"]
    assert info["success"] and q["lifted_object"] == tool
    assert q["object_height"] >= 0.2 and q["slip"] < tools_env.config.lift.max_slip


@pytest.mark.parametrize("tool", SELECTION_TOOLS)
def test_scripted_grasp_lifts_each_selection_tool(select_env, tool):
    select_env.reset(seed=3, options={"objects": [tool], "distractors": 0})
    info = scripted_grasp(select_env)
    assert info["success"] and info["quantities"]["lifted_object"] == tool


def test_an_object_that_slips_out_of_the_jaw_is_a_failure():
    env = make_env("task.objects=tools")
    env.reset(seed=4, options={"objects": ["pipe"]})
    slot = env.target_slots[0]
    pads = [env.model.geom(f"robot/{side}_pad").id for side in ("left", "right")]
    fingers = [env.model.geom(f"robot/{side}_finger_geom").id for side in ("left", "right")]
    env.model.geom_friction[[*env.slots.geom_ids[slot], *pads, *fingers], 0] = 0.02  # wet soap
    info = scripted_grasp(env)
    q = info["quantities"]
    assert q["attempted"] and q["grasped"]  # the jaw did close on it...
    assert not info["success"] and q["object_height"] < 0.1  # ...and it slid out
    env.close()


def test_the_fingers_close_at_the_robots_gripper_speed_and_do_not_climb_onto_a_thin_part(tools_env):
    """A gripper command that jumps lets the finger servos slam in at 1.6 m/s, 3 mm a physics step: a pad then
    sinks into the scissors' 9 mm loops, the contact pushes it up on top of them, and a grasp 2 cm off the
    best one lifts about half the time. At the robot's gripper speed the pads meet the parts' sides and hold."""
    speed = tools_env.robot.description.gripper_speed
    assert speed > 0
    tools_env.reset(seed=0, options={"objects": ["pipe"], "distractors": 0})  # the jaw starts open, in the air
    fingers = [tools_env.model.joint(f"robot/{side}_finger_joint").dofadr[0] for side in ("left", "right")]
    tools_env.set_gripper(closed=True)
    travel = tools_env.gripper_travel_time()
    assert travel == pytest.approx(tools_env.robot.description.gripper_open / speed)
    fastest = 0.0
    for _ in range(math.ceil(travel / tools_env.model.opt.timestep / GRIPPER_TICK_STEPS - 1e-9)):
        tools_env.simulate(GRIPPER_TICK_STEPS)
        fastest = max(fastest, float(np.abs(tools_env.data.qvel[fingers]).max()))
    assert fastest < 1.2 * speed and tools_env.gripper_travel_time() == 0.0
    lifted = 0
    for seed in range(10_000, 10_004):  # 2 of these 4 lifted with a jumping command
        tools_env.reset(seed=seed, options={"objects": ["scissors"], "distractors": 0})
        pose = choose_grasp(tools_env)
        xy = pose.xy + 0.02 * np.array([np.cos(pose.yaw), np.sin(pose.yaw)])
        lifted += bool(scripted_grasp(tools_env, xy=xy, yaw=pose.yaw).get("success"))
    assert lifted == 4


def test_reset_options_put_exactly_the_named_object_and_k_distractors_in_the_tray(tools_env):
    obs, info = tools_env.reset(seed=5, options={"objects": ["hammer"], "distractors": 3})
    assert info["objects"][0] == "hammer" and len(info["objects"]) == 4
    assert all(name.startswith("random_") for name in info["objects"][1:])
    rows = obs["privileged"].reshape(-1, 7)
    assert np.all(np.any(rows[:4] != 0, axis=1)) and np.all(rows[4:] == 0)
    half = np.asarray(tools_env.config.tray.size) / 2
    assert np.all(np.abs(rows[:4, :2]) <= half) and np.all(np.abs(rows[:4, 2]) < 0.1)  # in the tray, at rest
    for slot in set(range(len(tools_env.slots))) - set(tools_env.active_slots):  # the rest are parked
        geoms = tools_env.slots.geom_ids[slot]
        assert np.all(tools_env.model.geom_contype[geoms] == 0)
        assert np.all(tools_env.model.geom_group[geoms] == PARKED_GROUP)
        assert tools_env.data.xpos[tools_env.slots.body_ids[slot], 2] < tools_env.tray.table_top
    _, again = tools_env.reset(options={"objects": ["hammer"], "distractors": 3})
    assert again["objects"][0] == "hammer" and len(again["objects"]) == 4


def test_reset_options_that_cannot_be_honoured_are_clear_errors(tools_env):
    with pytest.raises(skillforge.ConfigError, match="not in object set"):
        tools_env.reset(options={"objects": ["spirit_level"]})
    with pytest.raises(skillforge.ConfigError, match="task.objects.count"):
        tools_env.reset(options={"objects": ["hammer"], "distractors": 9})


def test_the_jaw_starts_at_yaw_zero_unless_start_yaw_range_spreads_it():
    def start_yaws(env):
        return [float(np.arctan2(*env.reset(seed=seed)[0]["proprio"][3:5])) for seed in range(4)]

    spread = make_env("task.objects.count=1", "task.cameras.render=false", "task.start.yaw_range=1.5708")
    fixed = make_env("task.objects.count=1", "task.cameras.render=false")
    try:
        assert np.ptp(start_yaws(spread)) > 0.3
        assert start_yaws(fixed) == pytest.approx([0.0] * 4, abs=0.01)  # as in pybullet's Kuka: angle 0
    finally:
        spread.close()
        fixed.close()


def test_first_frame_keeps_the_reset_image_through_the_episode_and_renews_it_at_reset():
    env = make_env("task.objects.count=1", "task.cameras.first_frame=true")
    try:
        obs, _ = env.reset(seed=3)
        first = obs["first_image"].copy()
        np.testing.assert_array_equal(obs["image"], first)
        for _ in range(3):
            obs, *_ = env.step(np.array([1.0, 0.0, 0.5], np.float32))
        np.testing.assert_array_equal(obs["first_image"], first)
        assert not np.array_equal(obs["image"], first)  # the arm moved in the current view
        obs, _ = env.reset(seed=4)
        np.testing.assert_array_equal(obs["first_image"], obs["image"])
        assert not np.array_equal(obs["first_image"], first)
    finally:
        env.close()
    plain = make_env("task.cameras.render=false")
    assert "first_image" not in plain.observation_space.spaces
    plain.close()


def test_the_wrist_camera_rides_the_hand_looks_down_the_approach_axis_and_turns_with_the_jaw():
    env = make_env("task.objects.count=1", "task.cameras.wrist=true")
    try:
        obs, _ = env.reset(seed=3)
        assert env.observation_space["wrist_image"].contains(obs["wrist_image"])
        assert obs["wrist_image"].shape == obs["image"].shape
        task = env.unwrapped
        model, data, site = task.model, task.data, task.tcp_site_id
        cam = model.camera("wrist_cam").id
        assert model.cam_bodyid[cam] == model.site_bodyid[site]  # on the hand: it moves with the jaw
        for action in ([0.0, 0.0, 0.0], [0.6, -0.4, 1.0]):
            obs, *_ = env.step(np.array(action, np.float32))
            camera, tcp = data.cam_xmat[cam].reshape(3, 3), data.site_xmat[site].reshape(3, 3)
            np.testing.assert_allclose(-camera[:, 2], tcp[:, 2], atol=1e-9)  # it looks along the approach axis
            np.testing.assert_allclose(camera[:, 0], tcp[:, 0], atol=1e-9)  # and turns with the jaw
            np.testing.assert_allclose(data.site_xpos[site] - data.cam_xpos[cam], 0.045 * tcp[:, 2], atol=1e-9)
        tray = np.array([0.25, 0.35, 0.45]) * 255  # looking down from 30 cm: mostly tray and object, lit
        assert np.abs(obs["wrist_image"].reshape(-1, 3).mean(axis=0) - tray).max() < 80
        assert task.view_config()["cameras.wrist"] is True  # a policy trained with it is refused without it
    finally:
        env.close()
    with pytest.raises(skillforge.ConfigError, match="task.cameras.wrist_fovy=0.0"):
        make_env("task.cameras.wrist=true", "task.cameras.wrist_fovy=0")
    plain = make_env("task.cameras.render=false")
    assert "wrist_image" not in plain.observation_space.spaces
    plain.close()


def test_episodes_swap_objects_without_recompiling_until_the_pool_is_spent(env):
    env.reset(seed=6)
    model, seen = env.model, []
    for _ in range(env.config.objects.pool_episodes - 1):
        _, info = env.reset()
        assert env.model is model
        seen.append(tuple(info["objects"]))
    assert len(set(seen)) > 1  # same model, different objects
    env.reset()
    assert env.model is not model  # a fresh pool


def test_rollouts_are_deterministic_for_a_seed():
    actions = np.random.default_rng(7).uniform(-1, 1, (20, 3))

    def rollout(env):
        obs, _ = env.reset(seed=11)
        observations, rewards = [obs], []
        for action in actions:
            obs, reward, terminated, truncated, _ = env.step(action)
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                break
        return {key: np.stack([o[key] for o in observations]) for key in obs} | {"reward": np.array(rewards)}

    first_env, second_env = make_env(), make_env()
    first = rollout(first_env)
    again = rollout(first_env)  # the same env, reset with the same seed after an episode
    other = rollout(second_env)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
        np.testing.assert_array_equal(first[key], other[key])
    first_env.close()
    second_env.close()


def test_a_nan_action_ends_the_episode_as_a_counted_fault_and_the_env_goes_on(env):
    first, _ = env.reset(seed=8)
    obs, reward, terminated, truncated, info = env.step(np.array([np.nan, 0.0, 0.0], dtype=np.float32))
    assert terminated and not truncated and reward == 0.0 and not info["success"]
    assert info["fault"] == "non-finite action" and env.unwrapped.faults["non-finite action"] >= 1
    np.testing.assert_array_equal(obs["image"], first["image"])  # nothing was simulated
    env.reset(seed=8)
    assert env.step(np.zeros(3, np.float32))[4]["fault"] == ""


def test_an_object_pushed_off_the_tray_ends_the_episode_as_a_counted_fault(env):
    env.reset(seed=8)
    task = env.unwrapped
    slot = task.active_slots[0]
    adr = task.slots.qpos_adr[slot]
    task.data.qpos[adr:adr + 3] += [0.6, 0.0, 0.0]  # as if the jaw had swept it over the wall
    _, _, terminated, _, info = env.step(np.zeros(3, np.float32))
    assert terminated and not info["success"] and info["fault"] == "object left the tray"
    assert task.faults["object left the tray"] >= 1
    env.reset(seed=8)
    assert env.step(np.zeros(3, np.float32))[4]["fault"] == ""


def test_manual_descent_has_a_five_d_action_and_closing_lifts():
    env = make_env("task.objects=tools", "task.actions.auto_descend=false")
    assert env.action_space.shape == (5,)
    env.reset(seed=9, options={"objects": ["rebar"]})
    _, _, terminated, _, info = env.step(np.array([0, 0, 0, 0, 1.0]))  # close high above the tray
    assert terminated and info["quantities"]["attempted"] and not info["success"]
    env.reset(seed=9, options={"objects": ["rebar"]})
    info = scripted_grasp(env)  # servo, descend with dz, then close
    assert info["success"] and info["quantities"]["lifted_object"] == "rebar"
    assert env.step_count > 6  # it had to descend by itself
    env.close()


def test_randomize_changes_cameras_light_and_colours_but_not_the_objects():
    env = make_env("task.cameras.randomize=true")
    env.reset(seed=10)
    cam, light, rgba = env.model.cam_pos.copy(), env.model.light_dir.copy(), env.model.geom_rgba.copy()
    env.reset()
    assert not np.allclose(cam, env.model.cam_pos) and not np.allclose(light, env.model.light_dir)
    assert not np.allclose(rgba, env.model.geom_rgba)
    assert choose_grasp(env) is None or choose_grasp(env).width < 0.08
    env.close()


def test_skillforge_run_with_the_scripted_learner_works_end_to_end(tmp_path, capsys):
    assert main(["run", "task=grasp", "learner=scripted", "run.episodes=2", f"run.root={tmp_path}",
                 "learner.progress=false", "task.objects=tools"]) == 0
    run_dir = tmp_path / capsys.readouterr().out.strip().splitlines()[-1]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["episodes"] == 2
    assert summary["reward"] == "sparse_lift" and (run_dir / "trace.rrd").is_file()


def test_the_scene_is_built_with_the_grasp_physics(env):
    assert env.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and env.model.opt.impratio == 10
    assert env.model.opt.timestep == 0.002
    pad = env.model.geom("robot/left_pad").id
    assert env.model.geom_condim[pad] == 4 and env.model.geom_friction[pad, 0] == 1.0
