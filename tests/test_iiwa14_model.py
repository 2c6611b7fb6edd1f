"""The iiwa 14 MJCF: loads in MuJoCo and Pinocchio, matches the data sheet, and its gripper works."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from skillforge.robot import Robot
from skillforge.robots.iiwa14 import IIWA14

DEG = math.pi / 180.0
LIMITS_DEG = (170, 120, 170, 120, 170, 120, 175)
AXES = ((0, 0, 1), (0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1))
LINK_OFFSETS = (0.1575, 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(IIWA14.mjcf_path))


def at_home(model: mujoco.MjModel, fingers: float = 0.0) -> mujoco.MjData:
    data = mujoco.MjData(model)
    for name, q in zip(IIWA14.arm_joints, IIWA14.home_qpos):
        data.joint(name).qpos = q
        data.actuator(IIWA14.arm_actuators[IIWA14.arm_joints.index(name)]).ctrl = q
    for name in IIWA14.finger_joints:
        data.joint(name).qpos = fingers
    for name in IIWA14.gripper_actuators:
        data.actuator(name).ctrl = fingers
    mujoco.mj_forward(model, data)
    return data


def test_every_name_the_description_uses_is_in_the_model(model):
    for name in IIWA14.arm_joints + IIWA14.finger_joints:
        model.joint(name)
    for name in IIWA14.arm_actuators + IIWA14.gripper_actuators:
        model.actuator(name)
    model.site(IIWA14.tool_site)
    assert model.body(IIWA14.base_body).parentid[0] == 0
    assert (model.nq, model.nv, model.nu) == (9, 9, 9)


def test_the_file_keeps_the_grasp_physics_options(model):
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)
    assert model.vis.quality.shadowsize == 0
    assert model.ncam == 0


def test_pinocchio_reads_the_same_joints_limits_and_tool_frame(model):
    pin_model = pin.buildModelFromMJCF(str(IIWA14.mjcf_path))
    assert [pin_model.names[i] for i in range(1, pin_model.njoints)] == list(IIWA14.arm_joints + IIWA14.finger_joints)
    assert pin_model.existFrame(IIWA14.tool_site)
    np.testing.assert_allclose(pin_model.lowerPositionLimit, model.jnt_range[:, 0])
    np.testing.assert_allclose(pin_model.upperPositionLimit, model.jnt_range[:, 1])
    # Pinocchio folds the fixed base into the universe's inertia, so the totals are compared.
    assert sum(inertia.mass for inertia in pin_model.inertias) == pytest.approx(model.body_mass.sum())


def test_joint_limits_axes_and_offsets_follow_the_data_sheet(model):
    for i, name in enumerate(IIWA14.arm_joints):
        joint = model.joint(name)
        np.testing.assert_allclose(joint.range, [-LIMITS_DEG[i] * DEG, LIMITS_DEG[i] * DEG], atol=1e-7)
        np.testing.assert_allclose(joint.axis, AXES[i])
        np.testing.assert_allclose(model.body_pos[joint.bodyid[0]], [0.0, 0.0, LINK_OFFSETS[i]])
    np.testing.assert_allclose(model.site("flange").pos, [0.0, 0.0, 0.045])


def test_velocity_limits_are_the_iiwa14_data_sheet():
    np.testing.assert_allclose(np.array(IIWA14.max_joint_velocity) / DEG, [85, 85, 100, 75, 130, 135, 135])


def test_masses_and_inertias_are_plausible(model):
    arm_mass = sum(model.body(f"link{i}").mass[0] for i in range(1, 8)) + model.body("base").mass[0]
    assert 25.0 < arm_mass < 32.0  # the iiwa 14 weighs about 30 kg
    assert 0.5 < model.body_subtreemass[model.body("hand").id] < 2.0
    for body in range(1, model.nbody):
        a, b, c = sorted(model.body_inertia[body])
        assert a > 0.0 and a + b >= c  # a real rigid body


def test_rest_and_home_poses_are_free_of_contacts(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    for fingers in (IIWA14.gripper_closed, IIWA14.gripper_open):
        assert at_home(model, fingers).ncon == 0


def test_tcp_sits_between_the_pads_pointing_out_of_the_flange(model):
    data = at_home(model, IIWA14.gripper_open)
    flange_rot = data.site("flange").xmat.reshape(3, 3)
    tcp_in_flange = flange_rot.T @ (data.site("tcp").xpos - data.site("flange").xpos)
    np.testing.assert_allclose(tcp_in_flange, [0.0, 0.0, 0.107], atol=1e-9)
    np.testing.assert_allclose(data.site("tcp").xmat, data.site("flange").xmat, atol=1e-9)
    pad_mid = (data.geom("left_pad").xpos + data.geom("right_pad").xpos) / 2.0
    np.testing.assert_allclose(pad_mid, data.site("tcp").xpos, atol=1e-9)


def test_gripper_opens_to_about_9_cm_and_closes_in_simulation(model):
    data = at_home(model, IIWA14.gripper_closed)
    for name in IIWA14.gripper_actuators:
        data.actuator(name).ctrl = IIWA14.gripper_open
    mujoco.mj_step(model, data, nstep=250)
    inner_gap = data.geom("left_pad").xpos[1] - data.geom("right_pad").xpos[1] - 2 * model.geom("left_pad").size[1]
    assert 0.08 < inner_gap < 0.09
    for name in IIWA14.gripper_actuators:
        data.actuator(name).ctrl = IIWA14.gripper_closed
    mujoco.mj_step(model, data, nstep=250)
    np.testing.assert_allclose([data.joint(n).qpos[0] for n in IIWA14.finger_joints], 0.0, atol=1e-4)
    assert data.ncon == 0  # closed pads stop 2 mm apart


def test_gripper_holds_a_box_against_gravity():
    robot = Robot(IIWA14)
    tcp = at_home(robot.model).site("tcp").xpos.copy()
    spec = robot.load_spec()
    box = spec.worldbody.add_body(name="box", pos=tcp)
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02] * 3, mass=0.2, condim=4)
    model = spec.compile()
    data = at_home(model, IIWA14.gripper_open)
    model.opt.gravity[:] = 0.0  # close first, then let the box hang
    for name in IIWA14.gripper_actuators:
        data.actuator(name).ctrl = IIWA14.gripper_closed
    mujoco.mj_step(model, data, nstep=250)
    assert data.joint(IIWA14.finger_joints[0]).qpos[0] == pytest.approx(0.019, abs=1e-3)
    model.opt.gravity[:] = (0.0, 0.0, -9.81)
    start = data.body("box").xpos.copy()
    mujoco.mj_step(model, data, nstep=500)
    assert np.linalg.norm(data.body("box").xpos - start) < 2e-3


def test_attaches_to_a_scene_under_a_prefix():
    scene = mujoco.MjSpec()
    scene.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    scene.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    scene.option.impratio = 10.0
    scene.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1])
    mount = scene.worldbody.add_frame(pos=[0.2, -0.1, 0.0])
    scene.attach(Robot(IIWA14).load_spec(), prefix="robot/", frame=mount)
    model = scene.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.body("robot/base").xpos, [0.2, -0.1, 0.0])
    assert model.actuator("robot/actuator1").id >= 0 and data.ncon == 0
