"""mink IK reaches reachable tool poses within tolerance, inside the joint limits, fingers untouched."""

from __future__ import annotations

import numpy as np
import pytest

from skillforge.errors import IKError
from skillforge.geometry import rotation_angle, top_down_rotation, yaw_of
from skillforge.ik import InverseKinematics
from skillforge.robot import Robot
from skillforge.robots.iiwa14 import IIWA14


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot(IIWA14)


@pytest.fixture(scope="module")
def ik(robot) -> InverseKinematics:
    return robot.ik


def reachable_targets(ik: InverseKinematics, n: int, seed: int = 0):
    """Tool poses of random configurations inside the limits: reachable by construction."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield ik.forward(rng.uniform(ik.lower, ik.upper))


def test_reaches_random_reachable_targets_inside_the_limits(robot, ik):
    for target_pos, target_rot in reachable_targets(ik, 40):
        result = ik.solve(robot.home_qpos, target_pos, target_rot)
        assert result.converged
        assert result.position_error < 1e-3 and result.orientation_error < 1e-2
        assert np.all(result.q_arm >= ik.lower) and np.all(result.q_arm <= ik.upper)
        pos, rot = robot.kinematics.tool_pose(result.q_arm)  # checked by the other model too
        assert np.linalg.norm(pos - target_pos) < 1e-3 and rotation_angle(rot, target_rot) < 1e-2


def test_reports_the_errors_of_the_pose_it_returns(robot, ik):
    target_pos, target_rot = next(reachable_targets(ik, 1, seed=5))
    result = ik.solve(robot.home_qpos, target_pos, target_rot)
    pos, rot = ik.forward(result.q_arm)
    assert result.position_error == pytest.approx(np.linalg.norm(pos - target_pos), abs=1e-9)
    assert result.orientation_error == pytest.approx(rotation_angle(rot, target_rot), abs=1e-6)
    assert result.iterations >= 1


def test_a_target_at_the_start_pose_takes_no_iterations(robot, ik):
    pos, rot = ik.forward(robot.home_qpos)
    result = ik.solve(robot.home_qpos, pos, rot)
    assert result.converged and result.iterations == 0
    np.testing.assert_allclose(result.q_arm, robot.home_qpos)


def test_finger_joints_never_move(robot, ik):
    target_pos, target_rot = next(reachable_targets(ik, 1, seed=7))
    ik.solve(robot.home_qpos, target_pos, target_rot)
    finger_qpos = [ik.configuration.data.joint(n).qpos[0] for n in IIWA14.finger_joints]
    assert finger_qpos == [0.0, 0.0]


def test_an_unreachable_target_fails_softly_within_the_limits(robot, ik):
    result = ik.solve(robot.home_qpos, np.array([3.0, 0.0, 0.5]), top_down_rotation(0.0), max_iterations=20)
    assert not result.converged and result.position_error > 1.0
    assert np.all(result.q_arm >= ik.lower) and np.all(result.q_arm <= ik.upper)


def test_a_start_outside_the_limits_is_clipped_into_them(robot, ik):
    pos, rot = ik.forward(robot.home_qpos)
    start = robot.home_qpos.copy()
    start[1] = 3.0  # beyond joint 2's 120 degrees
    result = ik.solve(start, pos, rot)
    assert result.converged and result.q_arm[1] <= ik.upper[1]


@pytest.mark.parametrize(
    ("pos", "rot"),
    [
        ([np.nan, 0.0, 0.5], np.eye(3)),
        ([0.5, 0.0, np.inf], np.eye(3)),
        ([0.5, 0.0, 0.5], np.full((3, 3), np.nan)),
        ([0.5, 0.0, 0.5], 2.0 * np.eye(3)),  # not a rotation
        ([0.5, 0.0], np.eye(3)),  # wrong shape
    ],
)
def test_a_bad_target_raises_ik_error(robot, ik, pos, rot):
    with pytest.raises(IKError):
        ik.solve(robot.home_qpos, np.array(pos), rot)


def test_top_down_rotation_points_the_approach_axis_down():
    for yaw in (-2.5, -0.3, 0.0, 1.0, 3.0):
        rot = top_down_rotation(yaw)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(rot[:, 2], [0.0, 0.0, -1.0], atol=1e-12)
        np.testing.assert_allclose(rot[:, 1], [-np.sin(yaw), np.cos(yaw), 0.0], atol=1e-12)
        assert yaw_of(rot) == pytest.approx(yaw)


def test_home_is_top_down_with_yaw_zero(robot, ik):
    _, rot = ik.forward(robot.home_qpos)
    assert rotation_angle(rot, top_down_rotation(0.0)) < 1e-6
