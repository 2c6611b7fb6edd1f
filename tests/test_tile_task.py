"""The tile task: its config checks, success judged by physics, the suction cup, and the scripted expert."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from skillforge.errors import ConfigError
from skillforge.testing import check_task, make_env


@pytest.fixture(scope="module")
def env():
    env = make_env("tile", "task.views.render=false")
    yield env
    env.close()


def _seat(task, offset=(0.0, 0.0), tilt_deg: float = 0.0, lift: float = 0.001) -> None:
    """Put the tile over the target cell by hand and let go, as if a hand had just released it."""
    from scipy.spatial.transform import Rotation

    cfg = task.config
    cell = task.layout.cell_center(cfg)
    rot = Rotation.from_euler("zx", [task.layout.grid_yaw, np.radians(tilt_deg)]).as_matrix()
    pos = cell + [offset[0], offset[1], cfg.tile.thickness / 2 + lift]
    task.world.set_tile_pose(task.data, pos, rot)
    task.suction_on = True
    task._release()


def test_open_beyond_empties_the_three_cells_the_tile_slides_over_and_no_others():
    """By default only the target is empty; with task.grid.open_beyond the cells beyond it along the way in are too,
    on the side the tile slides up toward (it is levelled over them), and they collide with nothing."""
    from skillforge.tasks.tile.expert import thread_axis_yaw

    for open_beyond in (False, True):
        env = make_env("tile", "task.views.render=false", f"task.grid.open_beyond={str(open_beyond).lower()}")
        task = env.unwrapped
        env.reset(seed=3)
        empty = {cell for cell, g in task.world.installed.items() if task.model.geom_rgba[g, 3] == 0}
        assert all(task.model.geom_contype[task.world.installed[c]] == 0 for c in empty)
        target = task.layout.target
        if not open_beyond:
            assert empty == {target}
            continue
        assert len(empty) == 4 and target in empty
        cfg, layout = task.config, task.layout
        way = thread_axis_yaw(layout.cell_center(cfg)[:2]) + np.pi / 2
        toward = np.array([np.cos(way), np.sin(way)])
        for cell in empty - {target}:
            step = layout.cell_center(cfg, cell)[:2] - layout.cell_center(cfg)[:2]
            assert step @ toward > 0.2, (cell, step, toward)
        env.close()


def test_a_tile_set_down_square_on_the_flanges_is_installed_after_a_second_still(env):
    env.reset(seed=1)
    task = env.unwrapped
    _seat(task)
    still = [task.quantities()["success"]]
    for _ in range(30):  # 1.5 s; the arm holds still below
        env.step(np.zeros(7, np.float32))
        still.append(task.quantities()["success"])
    q = task.quantities()
    assert q["installed"] and q["released"] and q["tile_tilt_deg"] < 1.0 and q["tile_offset"] < 0.005
    assert not still[0] and still[-1]  # success waits for the second of stillness


def test_a_tile_off_centre_falls_through_or_tilts_and_is_not_installed(env):
    env.reset(seed=1)
    task = env.unwrapped
    _seat(task, offset=(0.05, 0.0))  # one edge off its flange: it drops in
    for _ in range(30):
        env.step(np.zeros(7, np.float32))
    q = task.quantities()
    assert not q["installed"] and not q["success"]


def test_bad_geometry_is_refused_with_the_fix():
    with pytest.raises(ConfigError, match="must exceed the opening"):
        make_env("tile", "task.tile.size=0.5")
    with pytest.raises(ConfigError, match="iso, bottom and side"):
        make_env("tile", "task.views.names=[top]")


def test_the_task_keeps_the_contract_and_its_expert_installs_tiles():
    env = make_env("tile", "task.views.render=false")
    report = check_task(env, episodes=2, seed=0)
    assert report["expert_success_rate"] == 1.0


def test_the_expert_plans_a_complete_path_that_touches_nothing(env):
    env.reset(seed=3)
    expert = env.unwrapped._expert
    assert expert is not None and expert.complete, expert.failed_at if expert else "no plan"
    phases = {w.phase for w in expert.path}
    assert {"thread", "level0", "seat", "release"} <= phases


def test_an_episode_can_start_with_the_tile_held_under_the_cell_and_the_expert_installs_it_from_there():
    """task.start=under_cell: the pick and the carry done (as IK skills would), the cup on, the tile tilted below
    the flanges; the context's first frame is still the tile on its cart, as in the demonstrations."""
    env = make_env("tile", "task.start=under_cell", "task.max_steps=150")
    task = env.unwrapped
    obs, _ = env.reset(seed=4)
    tile_pos, tile_rot = task.world.tile_pose(task.data)
    cell = task.layout.cell_center(task.config)
    assert task.suction_on and tile_pos[2] < cell[2] and np.degrees(np.arccos(tile_rot[2, 2])) > 20
    first = task.context_observation(obs)
    assert np.abs(first["image"].astype(int) - obs["image"].astype(int)).mean() > 2  # the cart's frame, not this one
    for _ in range(150):
        obs, _, terminated, truncated, info = env.step(task.expert_action())
        if terminated or truncated:
            break
    assert info["success"] and task.step_count < 140


def test_the_view_group_says_which_camera_the_episode_is_seen_by():
    """``view``: one-hot over task.views.names, so that a policy or critic can tell the views' learned scores apart."""
    env = make_env("tile", "task.start=under_cell", "task.views.render=false", "task.views.episode_view=random")
    task = env.unwrapped
    seen = set()
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        assert env.observation_space["view"].contains(obs["view"]) and obs["view"].sum() == 1
        assert task.config.views.names[int(np.argmax(obs["view"]))] == task.view
        seen.add(task.view)
    assert seen == set(task.config.views.names)


def test_the_robot_mask_marks_the_pixels_where_the_arm_is_drawn():
    """``robot_mask`` (task.views.robot_mask): the pixels that change when the robot is drawn invisible, and the
    observation space says so; off by default."""
    assert "robot_mask" not in make_env("tile", "task.views.render=false").observation_space.spaces
    env = make_env("tile", "task.views.robot_mask=true")
    task = env.unwrapped
    obs, _ = env.reset(seed=3)
    mask = obs["robot_mask"].astype(bool)
    assert env.observation_space["robot_mask"].contains(obs["robot_mask"]) and mask.sum() > 20
    seen_ids = task.renderer.render_geoms(task.data, task.view)  # the depth pass marks what the ids say is the robot
    assert np.array_equal(mask, np.isin(seen_ids, task._robot_geom_ids))
    plain = make_env("tile")  # no mask: the depth pass's colour frames are the plain renderer's
    action = np.full(env.action_space.shape, 0.5, np.float32)
    assert np.array_equal(plain.reset(seed=3)[0]["image"], obs["image"])
    assert np.array_equal(plain.step(action)[0]["image"], env.step(action)[0]["image"])
    obs, _ = env.reset(seed=3)
    task.model.geom_rgba[task._robot_geom_ids, 3] = 0.0  # the robot drawn fully transparent
    changed = (task.renderer.render(task.data, task.view) != obs["image"]).any(axis=-1)
    assert not (changed & ~mask).any() and changed.sum() >= 0.9 * mask.sum()


def test_the_held_group_is_the_tiles_pose_in_the_target_cells_frame():
    """``held``: the actor's view of the tile (where the cup took it, where the cell is), the critic's ``privileged``
    world-frame pose turned into the grid's frame."""
    env = make_env("tile", "task.start=under_cell", "task.views.render=false")
    task = env.unwrapped
    obs, _ = env.reset(seed=4)
    yaw = task.layout.grid_yaw
    to_cell = np.array([[np.cos(yaw), np.sin(yaw), 0.0], [-np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    held, privileged = obs["held"].reshape(3, 3), obs["privileged"].reshape(3, 3)
    assert np.allclose(held, privileged @ to_cell.T, atol=1e-5)
    assert env.observation_space["held"].contains(obs["held"])
    tile_pos, _ = task.world.tile_pose(task.data)
    assert np.isclose(np.linalg.norm(held[0]), np.linalg.norm(tile_pos - task.layout.cell_center(task.config)), atol=1e-5)


def test_an_unknown_start_is_refused():
    with pytest.raises(ConfigError, match="task.start=.ceiling. is not one of cart, under_cell"):
        make_env("tile", "task.start=ceiling")


def test_with_release_at_end_the_last_step_lets_go_and_is_judged_after_the_tile_settled():
    """A fixed-length segment: the cup ignores the action, and the expert's moves up to its release, run for
    exactly that many steps, end in an installed tile on the last step."""
    free = make_env("tile", "task.start=under_cell", "task.max_steps=150", "task.views.render=false")
    free.reset(seed=5)
    steps = 0
    while free.unwrapped._expert.phase != "release":
        free.step(free.unwrapped.expert_action())
        steps += 1
    env = make_env("tile", "task.start=under_cell", "task.release=at_end", f"task.max_steps={steps}",
                   "task.views.render=false")
    env.reset(seed=5)
    for k in range(steps):
        action = env.unwrapped.expert_action()
        action[6] = -1.0  # the cup holds anyway
        _, _, terminated, truncated, info = env.step(action)
        assert env.unwrapped.suction_on == (k < steps - 1)
    assert terminated and not truncated and info["success"]


def test_a_context_pool_replays_the_same_contexts_and_plans_each_once():
    env = make_env("tile", "task.start=under_cell", "task.context_pool=2", "task.views.episode_view=random")
    task = env.unwrapped
    seen: dict[tuple, np.ndarray] = {}
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        key = (tuple(task.layout.cell_center(task.config).round(6)), task.view)
        if key in seen:
            assert np.array_equal(seen[key], obs["image"])  # the same context, the same start, the same frame
        seen[key] = obs["image"]
    assert len(task._planned) == 2 and {view for _, view in seen} == {"iso", "bottom"}


def test_a_pooled_start_planned_once_is_loaded_from_disk_by_the_next_env_unchanged(tmp_path, monkeypatch):
    """tasks/tile/start_cache.py: the second env (another worker, a later run) plans nothing and starts exactly as
    the first did; a key that acts only after the start shares the plans, one the plan depends on does not."""
    import skillforge.tasks.tile.env as tile_env

    monkeypatch.setenv("SKILLFORGE_CACHE_DIR", str(tmp_path))
    args = ("task.start=under_cell", "task.context_pool=1", "task.views.render=false")
    first = make_env("tile", *args)
    obs, _ = first.reset(seed=0)
    expert_actions = [first.unwrapped.expert_action() for _ in range(3)]
    (entry,) = tmp_path.glob("tile-starts/*/0.npz")

    def no_planning(env):
        raise AssertionError("planned although the start was on disk")

    monkeypatch.setattr(tile_env, "plan_start", no_planning)
    second = make_env("tile", *args, "task.max_steps=50")
    again, _ = second.reset(seed=0)
    assert np.array_equal(obs["proprio"], again["proprio"]) and np.array_equal(obs["privileged"], again["privileged"])
    assert all(np.array_equal(a, second.unwrapped.expert_action()) for a in expert_actions)
    with pytest.raises(AssertionError, match="planned although"):  # the plan depends on the tile's size
        make_env("tile", *args, "task.tile.size=0.595").reset(seed=0)
    entry.write_bytes(b"torn")  # an unreadable entry is planned again, not trusted
    monkeypatch.undo()
    monkeypatch.setenv("SKILLFORGE_CACHE_DIR", str(tmp_path))
    replanned, _ = make_env("tile", *args).reset(seed=0)
    assert np.array_equal(obs["proprio"], replanned["proprio"])


def test_the_start_cache_key_holds_the_robot_files_bytes_not_where_the_checkout_lies(tmp_path):
    """A clone in another folder shares the planned starts; a changed robot file does not."""
    import shutil
    from types import SimpleNamespace

    from skillforge.tasks.tile.start_cache import plan_key

    task = make_env("tile", "task.views.render=false").unwrapped
    description = task.robot.description
    moved = tmp_path / "elsewhere" / Path(description.mjcf_path).name
    moved.parent.mkdir()
    shutil.copy(description.mjcf_path, moved)
    elsewhere = SimpleNamespace(config=task.config, robot=SimpleNamespace(
        description=dataclasses.replace(description, mjcf_path=moved)))
    assert plan_key(elsewhere) == plan_key(task)
    moved.write_text(moved.read_text() + "<!-- changed -->")
    assert plan_key(elsewhere) != plan_key(task)


def test_with_release_seat_a_tile_held_within_its_seat_region_is_seated_and_one_outside_is_not():
    """task.release=seat: the expert brings the tile over its cell 8 mm off (which at_end leaves on the webs, see
    benchmarks/tile_tolerance.py) and holds it there; the segment's end centres, squares and lowers it."""
    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.max_steps=90", "task.views.render=false")
    task = env.unwrapped
    env.reset(seed=5)
    assert not task.seat_reachable()  # held under the grid: nothing to seat yet
    expert = task.scripted_expert
    over = max(i for i, p in enumerate(expert.path) if p.phase == "over_cell")
    expert.path = [dataclasses.replace(p, pos=p.pos + np.array([0.008, 0.0, 0.0])) if k > over - 5 else p
                   for k, p in enumerate(expert.path[:over + 1])]
    for _ in range(90):
        _, _, terminated, truncated, info = env.step(task.expert_action())
        if terminated or truncated:
            break
    assert info["success"] and info["quantities"]["seated"]

    env.reset(seed=5)  # the same context, the tile never raised: let go where it is, it falls
    for _ in range(90):
        _, _, terminated, truncated, info = env.step(np.zeros(7, np.float32))
        if terminated or truncated:
            break
    assert not info["success"] and not info["quantities"]["seated"]


def test_start_spread_starts_along_the_experts_way_in_and_its_far_end_is_inside_the_seat_region():
    """task.start_spread: a training episode may start further along the demonstrated way in; at its far end
    (over the cell) the tile is seated with no action at all, at its near end nothing is."""
    from skillforge.tasks.tile.start import learned_span, start_under_cell

    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.max_steps=3", "task.views.render=false",
                   "task.start_spread=1.0")
    task = env.unwrapped
    starts = []
    for seed in (0, 1, 2):
        env.reset(seed=seed)
        first, over = learned_span(task.scripted_expert)
        assert first < task.scripted_expert.index - 1 <= over  # somewhere along the span, the expert goes on from there
        starts.append(task.scripted_expert.index)
    assert len(set(starts)) > 1
    for along, seated in ((1.0, True), (0.0, False)):
        env.reset(seed=5)
        start_under_cell(task, along)
        for _ in range(3):
            _, _, terminated, truncated, info = env.step(np.zeros(7, np.float32))
            if terminated or truncated:
                break
        assert info["quantities"]["seated"] is seated and info["success"] is seated
        assert task.step_count == 3  # seat.when=end: at the segment's end


def test_with_seat_miss_hold_a_tile_that_did_not_seat_stays_on_the_cup_at_the_segments_end():
    """task.seat.miss=hold: nothing is let go outside the seat region (the default lets it fall where it is)."""
    for miss, held in (("hold", True), ("let_go", False)):
        env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.seat.when=inside",
                       "task.max_steps=3", "task.views.render=false", f"task.seat.miss={miss}")
        env.reset(seed=5)
        for _ in range(3):
            _, _, terminated, truncated, info = env.step(np.zeros(7, np.float32))
        assert truncated and not info["success"] and not info["quantities"]["seated"]
        assert info["quantities"]["held"] is held and info["quantities"]["released"] is not held


def _entering_the_seat(recording: str, *overrides: str):
    """An env put back in a state recorded as a PPO policy brought the held tile into the seat region."""
    import mujoco

    entry = np.load(Path(__file__).parent / "data" / recording)
    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.seat.when=inside", "task.max_steps=80",
                   "task.suction.max_force=1e9", "task.seat.miss=hold", "task.actions.move_scale=0.035",
                   "task.actions.turn_scale=0.1", "task.actions.frame=tool", "task.views.render=false", *overrides)
    task = env.unwrapped
    env.reset(seed=int(entry["seed"]))
    d, m = task.data, task.model
    d.qpos[:], d.qvel[:], d.ctrl[:], d.qacc_warmstart[:] = entry["qpos"], entry["qvel"], entry["ctrl"], entry["qacc_warmstart"]
    d.time = float(entry["time"])
    m.eq_data[task.suction_eq] = entry["eq_data"]
    d.eq_active[task.suction_eq] = 1
    m.body_gravcomp[task.world.tile_body] = 1.0
    task.suction_on = True
    task.controller.target_pos, task.controller.target_rot = entry["target_pos"].copy(), entry["target_rot"].copy()
    mujoco.mj_forward(m, d)
    return task


def test_the_seat_aligns_the_tile_by_its_measured_pose_when_the_arm_lags_its_target():
    """The fit between the webs is 0.4 degrees. A seat that squared the controller's target rather than the tile
    jammed this one (recorded as a PPO policy brought it into the seat region pushing on a web, validation seed
    30000) on a web at 3.6 degrees: the arm lagged its target."""
    task = _entering_the_seat("tile_seat_entry.npz")
    assert task.seat_reachable()
    task._seat()
    task._let_go_and_settle()
    quantities = task.quantities()
    assert quantities["installed"] and quantities["success"], quantities


def test_the_seat_lifts_a_tile_pressed_flat_on_the_webs_clear_of_them_before_it_squares_it():
    """Recorded from run front's policy (validation seed 30002, 0.4 of the way): the tile lies on two webs 10
    degrees off square, the arm's target wound 150 mm past the tool and the cup's weld strained 13 degrees. A seat
    that lifted the tile's centre 1 cm over the webs and squared it by the weld's strained pose left it on them."""
    task = _entering_the_seat("tile_seat_on_webs.npz", "task.grid.open_beyond=true", "task.seat.max_yaw_deg=46")
    assert task.seat_reachable() and task._tile_touches_grid()
    task._seat()
    task._let_go_and_settle()
    quantities = task.quantities()
    assert quantities["installed"] and quantities["success"], quantities


def test_start_curriculum_moves_the_starts_back_from_the_far_end_at_a_fixed_pace():
    """task.start_curriculum=N: an env's first start is at the far end of the spread, later ones range further back,
    and from episode N on they are uniform over the whole spread; no outcome is read."""
    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.views.render=false",
                   "task.start_spread=0.8", "task.start_curriculum=10")
    task = env.unwrapped
    rng = np.random.default_rng(0)
    lows = []
    for starts in (0, 5, 10, 40):
        shares = []
        for _ in range(400):
            task.curriculum.starts = starts
            shares.append(task.curriculum.draw(rng))
        assert max(shares) <= 0.8
        lows.append(min(shares))
        task.curriculum.ended(min(shares), seated=True)  # the fixed pace reads no outcome
    assert lows[0] == pytest.approx(0.8) and lows[1] == pytest.approx(0.4, abs=0.01)
    assert lows[2] < 0.01 and lows[3] < 0.01
    task.curriculum.starts = 40
    env.reset(seed=0)
    assert task.curriculum.starts == 41  # each reset under the cell is one more start
    env.reset(seed=0, options={"evaluation": True})  # a judged episode: from the carry's end, not on the clock
    assert task.curriculum.starts == 41 and task.scripted_expert.index - 1 <= task.scripted_expert.carry_end() + 1


def test_the_seated_pace_moves_the_starts_back_a_stage_once_half_the_frontier_episodes_end_in_the_seat():
    """task.start_pace=seated: the low end stays while the episodes that start near it do not end in the seat, and
    moves back one stage once half of the last WINDOW of them do, forward again once almost none do; episodes
    started further along do not count."""
    from skillforge.tasks.tile.curriculum import FORWARD_RATE, WINDOW, StartCurriculum

    curriculum = StartCurriculum(spread=1.0, pace="seated", stage=0.1)
    for _ in range(3 * WINDOW):
        curriculum.ended(1.0, seated=False)
    assert curriculum.low() == pytest.approx(1.0)
    for stage in range(2):
        for k in range(WINDOW):
            curriculum.ended(1.0 - 0.1 * stage, seated=k % 2 == 0)
    assert curriculum.low() == pytest.approx(0.8)
    for k in range(3 * WINDOW):
        curriculum.ended(0.95, seated=True)  # started further along than a stage from the low end: not counted
        curriculum.ended(0.85, seated=k % 4 == 0)  # a quarter seated: between the two rates, the low end stays
    assert curriculum.low() == pytest.approx(0.8)
    for k in range(WINDOW):
        curriculum.ended(0.85, seated=k < FORWARD_RATE * WINDOW)  # almost none seated: a stage forward again
    assert curriculum.low() == pytest.approx(0.9)
    for _ in range(2 * WINDOW):
        curriculum.ended(0.95, seated=True)
        curriculum.ended(0.95, seated=False)  # half seated: back to 0.8
    assert curriculum.low() == pytest.approx(0.8)
    bounded = StartCurriculum(spread=1.0, episodes=100, pace="seated", stage=0.5)  # never faster than the fixed pace
    for _ in range(WINDOW):
        bounded.ended(0.9, seated=True)
    assert bounded.stages == 1 and bounded.low() == pytest.approx(1.0)
    bounded.starts = 75
    assert bounded.low() == pytest.approx(0.5)
    restored = StartCurriculum(spread=1.0, pace="seated", stage=0.1)
    restored.restore(curriculum.state())
    assert restored.low() == curriculum.low() and restored.frontier == curriculum.frontier


def test_start_frontier_draws_that_share_of_the_starts_within_a_stage_of_the_low_end():
    """task.start_frontier: with the low end far back, uniform draws seldom start near it; a frontier share puts
    that share there and keeps the rest over the whole range."""
    from skillforge.tasks.tile.curriculum import StartCurriculum

    def near_low(curriculum: StartCurriculum) -> float:
        rng = np.random.default_rng(0)
        draws = np.array([curriculum.draw(rng) for _ in range(4000)])
        assert draws.min() >= curriculum.low() and draws.max() <= curriculum.spread
        return float(np.mean(draws <= curriculum.low() + curriculum.stage))

    uniform = StartCurriculum(spread=1.0, pace="seated", stage=0.05, stages=14)  # the low end at 0.3
    focused = StartCurriculum(spread=1.0, pace="seated", stage=0.05, stages=14, frontier_share=0.5)
    assert uniform.low() == focused.low() == pytest.approx(0.3)
    assert near_low(uniform) == pytest.approx(0.05 / 0.7, abs=0.02)
    assert near_low(focused) == pytest.approx(0.5 + 0.5 * 0.05 / 0.7, abs=0.03)
    task = make_env("tile", "task.start=under_cell", "task.views.render=false", "task.start_spread=1.0",
                    "task.start_pace=seated", "task.start_frontier=0.5").unwrapped
    assert task.curriculum.frontier_share == 0.5


def test_a_seated_tile_counts_for_the_seated_pace_at_the_next_reset():
    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.seat.when=inside",
                   "task.views.render=false", "task.start_spread=1.0", "task.start_pace=seated")
    task = env.unwrapped
    env.reset(seed=0)  # starts at the far end, inside the seat region: the zero action seats it
    _, _, terminated, _, info = env.step(np.zeros(7, np.float32))
    assert terminated and info["quantities"]["seated"]
    env.reset(seed=1)
    assert list(task.curriculum.frontier) == [True]
    assert task.resume_state()["curriculum"]["frontier"] == [True]


def test_with_seat_when_inside_and_the_oracle_by_difference_a_seat_on_the_first_step_earns_its_progress():
    """The first step's change is counted from the state the episode starts in (observe_start), not given 0."""
    from skillforge.tasks.tile.start import start_under_cell

    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.seat.when=inside", "task.max_steps=30",
                   "task.views.render=false", "reward=tile_oracle", "reward.success_bonus=0",
                   "reward.installed_weight=0")
    task = env.unwrapped
    env.reset(seed=5)
    start_under_cell(task, 1.0)
    before = task.quantities()["progress"]
    task.reward_fn.observe_start(task.quantities(), None)
    _, reward, terminated, _, info = env.step(np.zeros(7, np.float32))
    assert terminated and info["success"]
    assert reward == pytest.approx(info["quantities"]["progress"] - before) and reward > 0


def test_with_seat_when_inside_a_tile_is_seated_on_the_first_step_it_is_in_the_region():
    from skillforge.tasks.tile.start import start_under_cell

    env = make_env("tile", "task.start=under_cell", "task.release=seat", "task.seat.when=inside", "task.max_steps=30",
                   "task.views.render=false")
    task = env.unwrapped
    env.reset(seed=5)
    start_under_cell(task, 1.0)
    _, _, terminated, _, info = env.step(np.zeros(7, np.float32))
    assert terminated and info["success"] and info["quantities"]["seated"] and task.step_count == 1


def test_tool_frame_actions_move_and_turn_along_the_tools_own_axes_and_the_expert_speaks_them():
    env = make_env("tile", "task.actions.frame=tool", "task.views.render=false")
    task = env.unwrapped
    env.reset(seed=2)
    rot = task.controller.target_rot
    action = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0], np.float32)
    dpos, drot = task.action_delta(action)
    a = task.config.actions
    np.testing.assert_allclose(dpos, a.move_scale * rot[:, 0])  # +x of the tool, wherever it points
    np.testing.assert_allclose(drot, a.turn_scale * rot[:, 2])  # a turn about the tool's own z
    world = make_env("tile", "task.views.render=false")
    world.reset(seed=2)
    expert_world = world.unwrapped.expert_action()
    expert_tool = task.expert_action()  # the same command, in the tool's axes
    np.testing.assert_allclose(task.action_delta(expert_tool)[0], world.unwrapped.action_delta(expert_world)[0],
                               atol=1e-6)
