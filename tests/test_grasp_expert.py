"""The grasp task's scripted expert: which grasp it picks, and that its choices still lift."""

import numpy as np
import pytest

from skillforge.config import compose
from skillforge.env_factory import build_env
from skillforge.plugin_manager import load_plugins
from skillforge.tasks.grasp.expert import (
    GraspPose,
    choose_grasp,
    grasp_at,
    nearest_good_grasp,
    scripted_grasp,
    soft_saturate,
    with_wide_cost,
)
from skillforge.tasks.grasp.objects.tools import TEST_TOOLS


def pose(x: float, yaw: float, score: float, blocked: int = 0, width: float = 0.02) -> GraspPose:
    return GraspPose(np.array([x, 0.0]), yaw, width, score, blocked)


def test_the_wide_cost_charges_only_the_width_beyond_five_cm():
    narrow, wide = pose(0.0, 0.0, 1.0, width=0.05), pose(0.0, 0.0, 1.0, width=0.07)
    assert with_wide_cost(narrow, 1.0).score == 1.0
    assert with_wide_cost(wide, 1.0).score == pytest.approx(3.0)  # 2 cm too wide at 1 per cm
    assert with_wide_cost(wide, 0.0) is wide


def test_with_the_wide_cost_the_expert_grasps_the_clamp_by_an_arm_not_across_bar_and_screw():
    def clamp_width(*overrides):
        env = make_env(*overrides)
        try:
            env.reset(seed=10_000, options={"objects": ["clamp"], "distractors": 0})
            return choose_grasp(env.unwrapped).width
        finally:
            env.close()

    assert clamp_width() > 0.06  # the best-holding grasp spans 66 mm of the 78 the jaw allows
    assert clamp_width("task.expert.wide_cost=1") < 0.03


def test_soft_saturation_keeps_the_unit_range_and_the_order_beyond_it():
    commands = np.array([-20.0, -np.e, -1.0, -0.3, 0.0, 0.5, 1.0, np.e, 20.0])
    soft = soft_saturate(commands)
    assert np.allclose(soft[2:7], commands[2:7])
    assert soft[7] == pytest.approx(2.0) and soft[1] == pytest.approx(-2.0)
    assert np.all(np.diff(soft) > 0)  # a larger command stays a larger label
    assert np.array_equal(np.clip(soft, -1, 1), np.clip(commands, -1, 1))  # the env moves the same


def test_the_soft_clipped_expert_moves_exactly_as_the_clipped_one_and_labels_the_whole_turn():
    def episode(*overrides):
        env = make_env(*overrides)
        try:
            env.reset(seed=10_001, options={"objects": ["scissors"], "distractors": 0})
            first = env.unwrapped.expert_action()
            info = scripted_grasp(env.unwrapped)
            return first, env.unwrapped.controller.target_pos.copy(), info["success"]
        finally:
            env.close()

    (clipped, clipped_end, clipped_ok), (soft, soft_end, soft_ok) = episode(), episode("task.expert.soft_clip=true")
    assert np.array_equal(np.clip(soft, -1, 1), clipped)
    assert np.max(np.abs(soft)) > 1.0  # the first step's turn or move is more than one step's worth
    assert np.allclose(soft_end, clipped_end) and soft_ok == clipped_ok


def test_without_slack_the_best_holding_grasp_wins_and_with_slack_the_nearest_good_one():
    best, near_but_worse, near_but_bad = pose(0.10, 0.0, 1.0), pose(0.01, 0.0, 1.2), pose(0.0, 0.0, 3.0)
    candidates = [best, near_but_worse, near_but_bad]
    jaw = np.zeros(2)
    assert nearest_good_grasp(candidates, 0.0, jaw, 0.0) is best
    assert nearest_good_grasp(candidates, 0.5, jaw, 0.0) is near_but_worse  # within the slack, 9 cm nearer
    assert nearest_good_grasp(candidates, 0.5, np.array([0.1, 0.0]), 0.0) is best
    assert nearest_good_grasp([], 0.5, jaw, 0.0) is None


def test_slack_never_trades_an_unblocked_grasp_for_a_blocked_one_and_turning_counts_as_distance():
    free, blocked = pose(0.10, 0.0, 1.0), pose(0.0, 0.0, 0.5, blocked=3)
    assert nearest_good_grasp([free, blocked], 5.0, np.zeros(2), 0.0) is free
    straight, turned = pose(0.03, 0.0, 1.0), pose(0.0, np.pi / 2, 1.0)  # 3 cm away, or a quarter turn away
    assert nearest_good_grasp([straight, turned], 0.5, np.zeros(2), 0.0) is straight


def make_env(*overrides: str):
    registry = load_plugins().registry
    return build_env(compose(registry, ["task=grasp", "learner=scripted", "task.objects=tools", "task.objects.count=1",
                                        "task.cameras.render=false", *overrides]))


@pytest.mark.parametrize("setting", ["task.expert.grasp_slack=0", "task.expert.grasp_slack=0.2",
                                     "task.expert.wide_cost=1"])
def test_the_expert_lifts_every_test_tool_with_slack_or_the_wide_cost(setting):
    env = make_env(setting)
    try:
        lifted = []
        for seed, tool in enumerate(TEST_TOOLS):
            env.reset(seed=5000 + seed, options={"objects": [tool], "distractors": 0})
            lifted.append(bool(scripted_grasp(env.unwrapped).get("success")))
        assert all(lifted), dict(zip(TEST_TOOLS, lifted))
    finally:
        env.close()


def _bar_points(y_low: float, y_high: float) -> np.ndarray:
    """Surface points of a bar along x (-5 to 5 cm) between ``y_low`` and ``y_high``, 1 cm tall."""
    x, y, z = np.meshgrid(np.linspace(-0.05, 0.05, 21), np.linspace(y_low, y_high, 6), [0.0, 0.01])
    return np.c_[x.ravel(), y.ravel(), z.ravel()]


def test_a_jaw_centred_on_what_it_spans_takes_in_a_part_that_comes_under_a_finger_or_refuses():
    """Across x at the origin: a 1 cm bar and one 4-5 cm away are spanned, and the jaw moves to 2.25 cm. Its
    fingers then reach 8 cm out, onto a bar at 6-7 cm the first look (to 5.8 cm) missed: that bar is spanned too,
    or, a little further out, the span is too wide and the grasp is refused."""
    near = np.vstack([_bar_points(-0.005, 0.005), _bar_points(0.04, 0.05)])
    axis, origin, com, none = np.array([1.0, 0.0]), np.zeros(2), np.zeros(2), np.zeros((0, 3))
    both = grasp_at(near, none, origin, axis, com)
    assert both is not None and both.width == pytest.approx(0.055) and both.xy[1] == pytest.approx(0.0225)
    three = grasp_at(np.vstack([near, _bar_points(0.062, 0.068)]), none, origin, axis, com)
    assert three is not None and three.width == pytest.approx(0.073) and three.xy[1] == pytest.approx(0.0315)
    assert grasp_at(np.vstack([near, _bar_points(0.066, 0.076)]), none, origin, axis, com) is None  # 81 mm


def test_mesh_faces_are_sampled_along_their_length_not_only_at_corners_and_midpoints():
    """A 25 cm band drawn as a mesh has expert points all along it (about every 2 cm: the grid inside a face is
    capped at 12 steps), not only at its corners and edge midpoints 12.5 cm apart."""
    import mujoco

    from skillforge.tasks.grasp.objects.model import ObjectModel
    from skillforge.tasks.grasp.objects.parts import plate
    from skillforge.tasks.grasp.surface import geom_surface

    band = plate([(-0.125, -0.01), (0.125, -0.01), (0.125, 0.01), (-0.125, 0.01)], 0.0, 0.004)
    spec = mujoco.MjSpec()
    ObjectModel(name="band", category="flat", parts=(band,), mass=0.1, friction=(0.6, 0.005, 0.0001),
                description="a 25 cm band").add_to_body(spec, spec.worldbody.add_body(name="band"), prefix="b/")
    model = spec.compile()
    points = geom_surface(model, model.geom("b/geom0").id)
    top = points[points[:, 2] > points[:, 2].max() - 1e-6]
    assert np.diff(np.unique(top[:, 0].round(5))).max() < 0.022  # under the pad's 24 mm
