"""KUKA LBR iiwa 14 R820 with a parallel-jaw gripper (model written from the published kinematics)."""

from __future__ import annotations

import math
from pathlib import Path

from skillforge.robot import RobotDescription, ToolGeometry

_DEG = math.pi / 180.0

IIWA14 = RobotDescription(
    name="iiwa14",
    mjcf_path=Path(__file__).parent / "iiwa14.xml",
    arm_joints=tuple(f"joint{i}" for i in range(1, 8)),
    arm_actuators=tuple(f"actuator{i}" for i in range(1, 8)),
    tool_site="tcp",
    # Elbow up, tool straight down (yaw 0) at about (0.554, 0, 0.356) m in the base frame.
    home_qpos=(0.0, 0.45, 0.0, -1.5, 0.0, math.pi - 1.95, 0.0),
    # iiwa 14 R820 data sheet: 85, 85, 100, 75, 130, 135, 135 deg/s.
    max_joint_velocity=tuple(v * _DEG for v in (85, 85, 100, 75, 130, 135, 135)),
    gripper_actuators=("left_finger_actuator", "right_finger_actuator"),
    gripper_open=0.043,  # m per finger: pads 88 mm apart
    gripper_closed=0.0,  # pads 2 mm apart; an object in between is squeezed with up to 20 N
    gripper_speed=0.2,  # m/s per finger: the jaw closes at 0.4 m/s (a fast gripper; a 2F-85 does 0.02-0.15), 0.4 mm a step
    finger_joints=("left_finger_joint", "right_finger_joint"),
    base_body="base",
    # iiwa14.xml: the TCP sits 0.107 m out of the flange, at the centre of the 30 x 20 mm pads, which therefore
    # reach 15 mm past it: a TCP at a surface point puts the pad tips 15 mm into it.
    tool=ToolGeometry(pad_reach=0.015, pad_length=0.030, pad_width=0.020, max_opening=0.088, min_opening=0.002),
)
