"""The rewards learned from video (eqs. 8-10) with the shipped translator, on real tile frames, and tile_oracle."""

import itertools

import numpy as np
import pytest
import torch

from skillforge.config import compose
from skillforge.env_factory import build_env
from skillforge.errors import ConfigError
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.context_translation.checkpoint import read_translator_file
from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.learners.context_translation.plugin import translator_file
from skillforge.plugins.learners.context_translation.sequences import from_payload
from skillforge.plugins.rewards.lfd.config import FeatureTrackingConfig, ImageTrackingConfig, LfdConfig
from skillforge.plugins.rewards.lfd.goal import window_starts
from skillforge.plugins.rewards.lfd.reward import TrackingReward
from skillforge.plugins.rewards.tile import TileOracle, TileOracleConfig
from skillforge.reward import ObservationReward

SHIPPED = "pretrained:tile-translator"


@pytest.fixture(scope="module")
def plugins():
    return load_plugins()


@pytest.fixture(scope="module")
def demo(plugins):
    """A demonstration filmed in a context no translator was trained or validated on, with its first frame."""
    env = build_env(compose(plugins.registry, ["task=tile"], need_learner=False))
    first = env.reset(seed=20_001, options={"view": "bottom"})[0]["image"]
    shown = env.demonstrate(25, 0, np.random.default_rng(20_001))
    return first, shown.images["bottom"]


def test_the_learned_rewards_and_the_oracle_are_registered(plugins):
    registry = plugins.registry
    for name in ("feature_tracking", "image_tracking", "lfd"):
        assert registry.get("reward", name).plugin.name == "lfd_rewards"
    assert registry.get("reward", "tile_oracle").plugin.name == "tile_rewards"


def test_a_learned_reward_without_a_translator_is_refused_when_the_run_is_built(plugins):
    resolved = compose(plugins.registry, ["task=tile", "reward=lfd"], need_learner=False)
    with pytest.raises(ConfigError, match="reward.translator=pretrained:tile-translator"):
        build_env(resolved)


def test_a_translator_source_that_names_nothing_is_refused_in_one_line(tmp_path):
    with pytest.raises(ConfigError, match="names no context translator"):
        TrackingReward(LfdConfig(translator=str(tmp_path / "missing.pt")))


def test_the_shipped_translator_carries_whole_demonstration_videos():
    sequences = from_payload(read_translator_file(translator_file(SHIPPED)))
    assert sequences.frames.shape == (16, 25, 48, 48, 3) and sequences.frames.dtype == np.uint8
    assert set(sequences.views) == {"iso", "bottom"} and len(sequences.strokes[0]) == 25
    assert sequences.strokes[0][0] == "reach" and sequences.strokes[0][-1] == "rest"


@pytest.mark.parametrize("config", [FeatureTrackingConfig, LfdConfig])
def test_the_installed_tile_scores_higher_than_the_tile_on_its_cart(config, demo):
    """At the episode's end the goal is the demonstrations' end: a frame of the tile resting on the flanges is
    nearer it than the context's first frame and than a frame of the tile mid-way."""
    first, frames = demo
    reward = TrackingReward(config(translator=SHIPPED))
    assert isinstance(reward, ObservationReward)
    reward.start_episode({"image": first}, 100)
    final, start, midway = (reward.score({}, {"image": frames[k]}, 100) for k in (24, 0, 12))
    assert final > midway > start
    assert reward.last_terms["feature"] < 0


def test_the_untrained_translator_of_the_same_shape_barely_tells_the_frames_apart(demo):
    """The 'generic features' baseline: the same network with weights never trained."""
    first, frames = demo
    trained = TrackingReward(FeatureTrackingConfig(translator=SHIPPED))
    generic = TrackingReward(FeatureTrackingConfig(translator=SHIPPED, untrained=True))
    spread = {}
    for name, reward in (("trained", trained), ("generic", generic)):
        reward.start_episode(first, 100)
        scores = [reward.score({}, frames[k], 100) for k in (0, 24)]
        spread[name] = (scores[1] - scores[0]) / abs(scores[0])
    assert spread["trained"] > 0.5 > 5 * abs(spread["generic"])


def test_image_tracking_reads_no_features_and_lfd_adds_omega_times_the_image_term(demo):
    first, frames = demo
    image = TrackingReward(ImageTrackingConfig(translator=SHIPPED))
    lfd = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.5))
    for reward in (image, lfd):
        reward.start_episode(first, 10)
    r_image = image.score({}, frames[5], 3)
    assert set(image.last_terms) == {"image"}
    r_lfd = lfd.score({}, frames[5], 3)
    assert r_lfd == pytest.approx(lfd.last_terms["feature"] + 0.5 * r_image, rel=1e-5)


def test_steps_follow_the_demonstrations_in_time_and_hold_their_end(demo):
    first, _ = demo
    reward = TrackingReward(LfdConfig(translator=SHIPPED, late_weight=1.0))
    reward.start_episode(first, 48)
    assert [reward.goal_index(s) for s in (0, 2, 24, 48, 60)] == [0, 1, 12, 24, 24]
    assert reward.goal.features.shape == (25, 100) and reward.goal.images.shape == (25, 3, 48, 48)


def test_frames_of_the_wrong_shape_or_a_missing_image_are_refused_in_one_line(demo):
    first, _ = demo
    reward = TrackingReward(LfdConfig(translator=SHIPPED))
    with pytest.raises(ConfigError, match="task.views.image_size=48"):
        reward.start_episode(np.zeros((64, 64, 3), np.uint8), 10)
    reward.start_episode(first, 10)
    with pytest.raises(ConfigError, match="reward.image_key"):
        reward.score({}, {"proprio": np.zeros(3)}, 1)
    with pytest.raises(ConfigError, match="uint8"):
        reward.score({}, first.astype(np.float32), 1)


def test_a_window_follows_each_demonstration_from_its_first_frame_of_a_move():
    strokes = [["reach", "carry", "thread", "level"], ["reach", "carry", "carry", "level"]]
    assert window_starts(strokes, "") == [0, 0]
    assert window_starts(strokes, "thread") == [2, 3]  # the second skips the move between frames: its next one
    with pytest.raises(ConfigError, match="reach, carry, thread, level"):
        window_starts(strokes, "fly")


def test_weights_that_make_no_reward_are_refused():
    with pytest.raises(ConfigError, match="not both 0"):
        TrackingReward(LfdConfig(translator=SHIPPED, feature_weight=0.0, image_weight=0.0))


def test_the_env_starts_the_reward_from_the_first_frame_and_scores_every_step(plugins):
    resolved = compose(plugins.registry, ["task=tile", "reward=feature_tracking", f"reward.translator={SHIPPED}",
                                          "task.max_steps=5"], need_learner=False)
    env = build_env(resolved)
    env.reset(seed=3)
    assert env.reward_fn.goal is not None and env.reward_fn.horizon == 5
    _, reward, *_ = env.step(np.zeros(7, np.float32))
    assert np.isfinite(reward) and reward < 0 and reward == pytest.approx(env.reward_fn.last_terms["feature"])


def test_tile_oracle_adds_progress_installed_and_success():
    reward = TileOracle(TileOracleConfig())
    idle = {"progress": 0.2, "installed": False, "success": False}
    assert reward(idle) == pytest.approx(0.2)
    assert reward({**idle, "progress": 0.9, "installed": True}) == pytest.approx(1.4)
    assert reward({"progress": 1.0, "installed": True, "success": True}) == pytest.approx(6.5)


def test_tile_oracle_by_difference_pays_progress_once_so_lingering_near_the_goal_earns_nothing():
    reward = TileOracle(TileOracleConfig())
    assert isinstance(reward, ObservationReward)
    reward.start_episode(None, 80)
    steps = [{"progress": p, "installed": False, "success": False} for p in (0.1, 0.4, 0.44, 0.44, 0.44)]
    returns = sum(reward.score(q, None, k + 1) for k, q in enumerate(steps))
    assert returns == pytest.approx(0.44 - 0.1)  # the last step's progress minus the first's, however long held
    reward.start_episode(None, 80)
    assert reward.score({"progress": 0.9, "installed": True, "success": True}, None, 1) == pytest.approx(5.5)
    plain = TileOracle(TileOracleConfig(difference=False))
    assert plain.score(steps[1], None, 1) == pytest.approx(0.4)


def test_a_context_seen_again_reuses_its_translated_goal(demo):
    first, frames = demo
    reward = TrackingReward(LfdConfig(translator=SHIPPED))
    reward.start_episode(first, 10)
    goal = reward.goal
    reward.start_episode(frames[3], 10)
    assert reward.goal is not goal
    reward.start_episode(first.copy(), 10)
    assert reward.goal is goal


def test_a_goal_translated_by_one_process_is_read_from_disk_by_the_next_bit_for_bit(demo, tmp_path, monkeypatch):
    """skillforge.disk_cache: the other env workers of a run, and later runs, translate no goal twice."""
    from skillforge.plugins.rewards.lfd.goal import TranslatedDemos

    monkeypatch.setenv("SKILLFORGE_CACHE_DIR", str(tmp_path))
    first, _ = demo
    made = TranslatedDemos(SHIPPED, from_stroke="thread").goal(first)
    assert len(list(tmp_path.glob("lfd-goals/*/*.npz"))) == 1

    def no_translation(*args):
        raise AssertionError("translated although the goal was on disk")

    monkeypatch.setattr(TranslatedDemos, "_translate", no_translation)
    read = TranslatedDemos(SHIPPED, from_stroke="thread").goal(first)
    assert torch.equal(read.features, made.features) and torch.equal(read.images, made.images)
    with pytest.raises(AssertionError, match="translated although"):  # another window: another goal
        TranslatedDemos(SHIPPED, from_stroke="").goal(first)


def test_the_difference_form_rewards_each_change_and_its_return_telescopes(demo):
    """reward.difference: step t gets score(t) - score(t-1), the first 0; so the return is last minus first and an
    offset common to every score of an episode (a context's look) cancels."""
    first, frames = demo
    plain = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005))
    changes = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, difference=True))
    for reward in (plain, changes):
        reward.start_episode(first, len(frames))
    scores = [plain.score({}, f, k + 1) for k, f in enumerate(frames)]
    steps = [changes.score({}, f, k + 1) for k, f in enumerate(frames)]
    assert steps[0] == 0.0 and steps[1:] == pytest.approx(np.diff(scores), abs=1e-7)
    assert sum(steps) == pytest.approx(scores[-1] - scores[0], abs=1e-6) and scores[-1] > scores[0]
    changes.start_episode(first, len(frames))  # a new episode starts without the last one's score
    assert changes.score({}, frames[0], 1) == 0.0


def test_a_step_cost_is_taken_off_every_step_of_either_form(demo):
    """reward.step_cost: the same constant off every step, so an episode pays its length; the scores are as without."""
    first, frames = demo
    for difference in (False, True):
        free = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest", difference=difference))
        paid = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest", difference=difference,
                                        step_cost=0.01))
        for reward in (free, paid):
            reward.start_episode(first, 80)
        for k, frame in enumerate(frames[:6]):
            assert paid.score({}, frame, k + 1) == pytest.approx(free.score({}, frame, k + 1) - 0.01, abs=1e-6)


def test_robot_pixels_masked_compares_only_the_pixels_where_no_robot_is(demo):
    """reward.robot_pixels=masked: pixels under the step's robot mask or the context frame's change nothing, the
    others do; an observation without the mask is refused in one line that names the fix."""
    first, frames = demo
    reward = TrackingReward(ImageTrackingConfig(translator=SHIPPED, robot_pixels="masked"))
    with pytest.raises(ConfigError, match="task.views.robot_mask=true"):
        reward.start_episode({"image": first}, 10)
    in_context, in_step = np.zeros((48, 48), np.uint8), np.zeros((48, 48), np.uint8)
    in_context[:, :10], in_step[30:, 20:] = 1, 1
    reward.start_episode({"image": first, "robot_mask": in_context}, 10)
    frame = frames[12]
    painted = frame.copy()
    painted[:, :10], painted[30:, 20:] = 255, 0
    outside = frame.copy()
    outside[5:15, 20:30] = 255
    base = reward.score({}, {"image": frame, "robot_mask": in_step}, 5)
    assert reward.score({}, {"image": painted, "robot_mask": in_step}, 5) == pytest.approx(base, abs=1e-7)
    assert abs(reward.score({}, {"image": outside, "robot_mask": in_step}, 5) - base) > 1e-4
    shown = TrackingReward(ImageTrackingConfig(translator=SHIPPED))
    shown.start_episode({"image": first}, 10)
    assert abs(shown.score({}, painted, 5) - shown.score({}, frame, 5)) > 1e-4


def test_goal_weight_takes_off_the_distance_to_the_installed_look_as_a_share_of_the_context_frames(demo):
    """reward.goal_weight: the score less w times the image distance to the goal's last frame over the context
    frame's (1 for the context frame itself); the installed tile is nearer that look than the tile mid-way."""
    first, frames = demo
    free = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest"))
    goal = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest", goal_weight=0.5))
    for reward in (free, goal):
        reward.start_episode(first, 80)
    terms = {}
    for k in (0, 12, 24):
        scored = goal.score({}, frames[k], 1)
        terms[k] = goal.last_terms["goal"]
        assert scored == pytest.approx(free.score({}, frames[k], 1) - 0.5 * terms[k], abs=1e-6)
    assert terms[24] < terms[12] and terms[24] < 0.5
    goal.score({}, first, 1)
    assert goal.last_terms["goal"] == pytest.approx(1.0, abs=1e-5)


def test_timing_nearest_scores_how_far_along_the_demonstrations_a_frame_looks_whatever_the_step(demo):
    """reward.timing=nearest: no clock; a demonstration's late frames score nearer 1 than its early ones at any
    step, and with the difference the first step counts from the start state (observe_start)."""
    first, frames = demo
    reward = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest"))
    reward.start_episode(first, 80)
    early, late = reward.score({}, frames[2], 1), reward.score({}, frames[24], 1)
    assert 0.0 <= early < late <= 1.0 and late > 0.8
    assert reward.score({}, frames[24], 70) == pytest.approx(late)
    changes = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest", difference=True))
    changes.start_episode(first, 80)
    changes.observe_start({}, frames[2])
    assert changes.score({}, frames[24], 1) == pytest.approx(late - early, abs=1e-6)


def test_timing_tracked_moves_the_match_at_most_track_reach_a_step_and_follows_a_demonstration(demo):
    """reward.timing=tracked: the start frame is matched among all goal frames; after it a late frame cannot score
    more than track_reach ahead of the last match, and a demonstration played frame by frame is followed to its
    end. A new episode matches its first frame anew."""
    first, frames = demo
    nearest = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest"))
    nearest.start_episode(first, 80)
    early, late = nearest.score({}, frames[2], 1), nearest.score({}, frames[24], 1)
    reward = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="tracked", track_reach=0.1))
    reward.start_episode(first, 80)
    assert reward.score({}, frames[2], 1) == pytest.approx(early, abs=1e-6)
    jumped = reward.score({}, frames[24], 2)
    assert abs(jumped - early) <= 0.1 + 1e-6 < late - early
    reward.start_episode(first, 80)
    followed = [reward.score({}, frame, step) for step, frame in enumerate(frames, 1)]
    assert followed[-1] > 0.8 and max(abs(b - a) for a, b in itertools.pairwise(followed)) <= 0.1 + 1e-6
    reward.start_episode(first, 80)
    assert reward.score({}, frames[24], 1) == pytest.approx(late, abs=1e-6)
    tiny = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="tracked", track_reach=1e-4))
    tiny.start_episode(first, 80)  # a reach under half a frame's spacing still keeps the frame nearest the match
    held = tiny.score({}, frames[2], 1)
    assert abs(tiny.score({}, frames[24], 2) - held) <= 0.5 / (tiny.goal.frames - 1) + 1e-6


def test_the_fast_step_path_computes_the_equations_of_the_eager_networks(demo):
    """encode runs a frozen copy of the encoder and timing=nearest's image distances use one product with the goal's
    frames: both must give what the eager encoder and eq. (9)'s mean squared pixel difference give."""
    first, frames = demo
    reward = TrackingReward(LfdConfig(translator=SHIPPED, image_weight=0.005, timing="nearest"))
    reward.start_episode(first, 80)
    image = frames_to_tensor(frames[12], "cpu")
    eager = reward.demos.model.encoder(image[None])[0][0]
    torch.testing.assert_close(reward.demos.encode(image), eager, atol=1e-5, rtol=1e-5)
    goal = reward.goal
    distance = (torch.mean((goal.features - eager) ** 2, dim=1)
                + 0.005 * torch.mean((goal.images - image) ** 2, dim=(1, 2, 3)))
    above = distance - distance.min()
    weights = torch.softmax(-above / (0.1 * float(above.mean())), dim=0)
    expected = float(weights @ torch.linspace(0.0, 1.0, goal.frames))
    assert reward.score({}, frames[12], 1) == pytest.approx(expected, abs=1e-4)
