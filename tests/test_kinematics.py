"""Pinocchio's kinematics and gravity agree with MuJoCo's on the same MJCF."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from skillforge.errors import RobotModelError
from skillforge.kinematics import PinocchioKinematics
from skillforge.robots.iiwa14 import IIWA14


@pytest.fixture(scope="module")
def kin() -> PinocchioKinematics:
    return PinocchioKinematics(IIWA14)


@pytest.fixture(scope="module")
def mj():
    model = mujoco.MjModel.from_xml_path(str(IIWA14.mjcf_path))
    return model, mujoco.MjData(model)


def random_configurations(kin: PinocchioKinematics, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(kin.lower_limits, kin.upper_limits), rng.uniform(0.0, 0.043, size=2)


def mujoco_at(mj, q_arm, q_fingers):
    model, data = mj
    data.qpos[:7], data.qpos[7:] = q_arm, q_fingers
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    return model, data


def test_tool_pose_matches_mujoco_over_random_configurations(kin, mj):
    for q_arm, q_fingers in random_configurations(kin, 60):
        _, data = mujoco_at(mj, q_arm, q_fingers)
        pos, rot = kin.tool_pose(q_arm)
        site = data.site(IIWA14.tool_site)
        np.testing.assert_allclose(pos, site.xpos, atol=1e-6)
        angle = np.arccos(np.clip((np.trace(rot.T @ site.xmat.reshape(3, 3)) - 1.0) / 2.0, -1.0, 1.0))
        assert angle < 1e-6


def test_frame_jacobian_matches_mujoco_site_jacobian(kin, mj):
    for q_arm, q_fingers in random_configurations(kin, 20, seed=1):
        model, data = mujoco_at(mj, q_arm, q_fingers)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, model.site(IIWA14.tool_site).id)
        np.testing.assert_allclose(kin.frame_jacobian(q_arm), np.vstack([jacp, jacr])[:, :7], atol=1e-9)


def test_gravity_matches_mujoco_bias_at_rest(kin, mj):
    for q_arm, q_fingers in random_configurations(kin, 50, seed=2):
        _, data = mujoco_at(mj, q_arm, q_fingers)
        np.testing.assert_allclose(kin.gravity(q_arm, q_fingers), data.qfrc_bias[:7], atol=1e-8)


def test_mass_matrix_matches_mujoco(kin, mj):
    for q_arm, q_fingers in random_configurations(kin, 10, seed=3):
        model, data = mujoco_at(mj, q_arm, q_fingers)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        np.testing.assert_allclose(kin.mass_matrix(q_arm, q_fingers), full[:7, :7], atol=1e-9)


def test_arm_limits_come_from_the_model(kin):
    np.testing.assert_allclose(kin.upper_limits, -kin.lower_limits)
    assert kin.upper_limits[6] == pytest.approx(np.deg2rad(175.0), abs=1e-7)


def test_wrong_configuration_shape_is_refused(kin):
    with pytest.raises(ValueError, match="7 arm joints"):
        kin.tool_pose(np.zeros(6))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"tool_site": "no_such_site"}, "frame 'no_such_site'"),
        ({"arm_joints": ("joint1", "no_such_joint")}, "joint 'no_such_joint'"),
        ({"mjcf_path": "/no/such/file.xml"}, "cannot read"),
    ],
)
def test_a_description_that_does_not_fit_the_model_raises(change, message):
    with pytest.raises(RobotModelError, match=message):
        PinocchioKinematics(dataclasses.replace(IIWA14, **change))
