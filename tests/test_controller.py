"""Cartesian commands, turned into joint targets and simulated by MuJoCo, move the tool as asked."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from skillforge.controller import CartesianController
from skillforge.errors import ActionError
from skillforge.geometry import rotation_angle, top_down_rotation, yaw_of
from skillforge.robot import Robot, RobotConfig
from skillforge.robots.iiwa14 import IIWA14

BASE_POS = (0.3, -0.2, 0.1)
SUBSTEPS = 25  # 0.05 s of control per command


class SimulatedArm:
    """The robot attached to an empty scene at its base position, driven through its position actuators."""

    def __init__(self, robot: Robot) -> None:
        scene = mujoco.MjSpec()
        scene.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        scene.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        scene.option.impratio = 10.0
        scene.attach(robot.load_spec(), prefix="robot/", frame=scene.worldbody.add_frame(pos=robot.base_pos))
        self.model = scene.compile()
        self.data = mujoco.MjData(self.model)
        self.qpos_adr = [self.model.joint("robot/" + n).qposadr[0] for n in IIWA14.arm_joints]
        self.ctrl_ids = [self.model.actuator("robot/" + n).id for n in IIWA14.arm_actuators]
        self.data.qpos[self.qpos_adr] = robot.home_qpos
        self.data.ctrl[self.ctrl_ids] = robot.home_qpos
        mujoco.mj_forward(self.model, self.data)

    @property
    def q_arm(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr].copy()

    def apply(self, q_target: np.ndarray, substeps: int = SUBSTEPS) -> None:
        self.data.ctrl[self.ctrl_ids] = q_target
        mujoco.mj_step(self.model, self.data, nstep=substeps)

    def tool(self) -> tuple[np.ndarray, np.ndarray]:
        site = self.data.site("robot/" + IIWA14.tool_site)
        return site.xpos.copy(), site.xmat.reshape(3, 3).copy()


@pytest.fixture()
def robot() -> Robot:
    return Robot(IIWA14, RobotConfig(base_pos=BASE_POS))


def test_reset_holds_the_current_pose_in_the_world_frame(robot):
    arm = SimulatedArm(robot)
    controller = CartesianController(robot)
    controller.reset(arm.q_arm)
    pos, rot = arm.tool()
    np.testing.assert_allclose(controller.target_pos, pos, atol=1e-9)
    assert controller.target_yaw == pytest.approx(yaw_of(rot), abs=1e-9)
    np.testing.assert_allclose(controller.command(arm.q_arm, np.zeros(3), 0.0), arm.q_arm, atol=1e-9)


def test_small_commands_move_the_simulated_tool_accordingly(robot):
    arm = SimulatedArm(robot)
    controller = robot.controller()
    controller.reset(arm.q_arm)
    start_pos, start_rot = arm.tool()
    rng = np.random.default_rng(0)
    total, total_yaw = np.zeros(3), 0.0
    for _ in range(30):
        dpos, dyaw = rng.uniform(-0.01, 0.01, size=3), rng.uniform(-0.05, 0.05)
        arm.apply(controller.command(arm.q_arm, dpos, dyaw))
        total, total_yaw = total + dpos, total_yaw + dyaw
    arm.apply(controller.command(arm.q_arm, np.zeros(3), 0.0), substeps=250)  # let the servos settle
    pos, rot = arm.tool()
    np.testing.assert_allclose(pos, start_pos + total, atol=3e-3)
    expected_rot = top_down_rotation(yaw_of(start_rot) + total_yaw)
    assert rotation_angle(rot, expected_rot) < 0.02


def test_one_step_moves_the_tool_most_of_the_way_in_one_control_period(robot):
    arm = SimulatedArm(robot)
    controller = robot.controller()
    controller.reset(arm.q_arm)
    start, _ = arm.tool()
    step = np.array([0.0, 0.0, 0.02])
    arm.apply(controller.command(arm.q_arm, step, 0.0), substeps=50)
    moved, _ = arm.tool()
    assert np.dot(moved - start, step) / np.dot(step, step) > 0.7


def test_bounds_clip_the_target(robot):
    low, high = np.array([0.5, -0.5, 0.2]), np.array([1.0, 0.5, 0.6])
    controller = CartesianController(robot, bounds=(low, high))
    controller.reset(robot.home_qpos)
    controller.command(robot.home_qpos, np.array([0.0, 0.0, -1.0]), 0.0)
    assert controller.target_pos[2] == pytest.approx(low[2])
    assert controller.last_result is not None and controller.last_result.converged


def test_an_unreachable_target_does_not_wind_up(robot):
    controller = CartesianController(robot)
    controller.reset(robot.home_qpos)
    q = controller.command(robot.home_qpos, np.array([5.0, 0.0, 0.0]), 0.0)
    reached, _ = controller.tool_pose(q)
    np.testing.assert_allclose(controller.target_pos, reached, atol=1e-9)
    assert np.linalg.norm(reached - np.asarray(BASE_POS)) < 1.5  # the arm's reach, not 5 m


@pytest.mark.parametrize(("dpos", "dyaw"), [([np.nan, 0.0, 0.0], 0.0), ([0.0, 0.0, 0.0], np.inf), ([0.0, 0.0], 0.0)])
def test_a_non_finite_or_misshapen_command_raises_action_error(robot, dpos, dyaw):
    controller = CartesianController(robot)
    with pytest.raises(ActionError):
        controller.command(robot.home_qpos, np.array(dpos), dyaw)
