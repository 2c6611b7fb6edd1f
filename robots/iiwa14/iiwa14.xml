<!--
  KUKA LBR iiwa 14 R820 with a parallel-jaw gripper, written for skillforge from the published
  kinematics (link offsets, axes, joint and velocity limits of the iiwa 14 R820 data sheet).
  Shapes are capsules and boxes: good enough to grasp with, not a visual replica.

  Conventions
  - Every body frame sits on its joint; at q = 0 the arm stands straight up (+z).
  - Joint axes z, y, z, -y, z, y, z; the flange is 0.045 m above joint 7.
  - Finger joints measure each finger's opening: 0 is closed (pads 2 mm apart), 0.043 is open
    (pads 88 mm apart). The two finger actuators take the same command.
  - Site "tcp" sits between the pads, 0.107 m out of the flange; its z axis is the approach axis
    and its y axis the closing axis.
  - Bodies carry gravcomp="1": like the real controller, the position servos do not fight gravity.
  - Only named default classes, so the file attaches to any scene with MjSpec.attach.
  - This file holds only the robot: Pinocchio's MJCF parser keeps the first body tree only.
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
  </visual>

  <default>
    <default class="iiwa">
      <joint type="hinge" armature="0.1" damping="0.5"/>
      <geom type="capsule" contype="1" conaffinity="1" condim="3" friction="0.8 0.005 0.0001"
            rgba="0.93 0.45 0.12 1"/>
      <site group="4" rgba="0.2 0.8 0.2 1" size="0.005"/>
      <default class="iiwa_grey">
        <geom rgba="0.55 0.55 0.6 1"/>
      </default>
      <default class="gripper">
        <geom type="box" rgba="0.2 0.2 0.22 1"/>
        <default class="finger">
          <joint type="slide" range="0 0.043" armature="0.01" damping="1"/>
          <position kp="2000" kv="40" ctrlrange="0 0.043" forcerange="-20 20"/>
        </default>
        <default class="pad">
          <geom type="box" condim="4" friction="1 0.005 0.0001" solref="0.01 1"
                solimp="0.95 0.99 0.001" rgba="0.1 0.1 0.1 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="iiwa" gravcomp="1">
      <inertial pos="0 0 0.07" mass="6.5" diaginertia="0.03851 0.03851 0.05265"/>
      <geom name="base_geom" class="iiwa_grey" type="cylinder" fromto="0 0 0 0 0 0.15" size="0.09"/>

      <body name="link1" pos="0 0 0.1575" gravcomp="1">
        <inertial pos="0 0 0.09" mass="4.8" diaginertia="0.02816 0.02816 0.02352"/>
        <joint name="joint1" axis="0 0 1" range="-2.96705973 2.96705973"/>
        <geom name="link1_geom" type="cylinder" fromto="0 0 0.004 0 0 0.2025" size="0.07"/>

        <body name="link2" pos="0 0 0.2025" gravcomp="1">
          <inertial pos="0 0 0.09" mass="4.8" diaginertia="0.02849 0.02849 0.02352"/>
          <joint name="joint2" axis="0 1 0" range="-2.0943951 2.0943951"/>
          <geom name="link2_geom" fromto="0 0 0 0 0 0.2045" size="0.07"/>

          <body name="link3" pos="0 0 0.2045" gravcomp="1">
            <inertial pos="0 0 0.1" mass="3.7" diaginertia="0.02214 0.02214 0.01563"/>
            <joint name="joint3" axis="0 0 1" range="-2.96705973 2.96705973"/>
            <geom name="link3_geom" fromto="0 0 0 0 0 0.2155" size="0.065"/>

            <body name="link4" pos="0 0 0.2155" gravcomp="1">
              <inertial pos="0 0 0.09" mass="3.5" diaginertia="0.01732 0.01732 0.01479"/>
              <joint name="joint4" axis="0 -1 0" range="-2.0943951 2.0943951"/>
              <geom name="link4_geom" fromto="0 0 0 0 0 0.1845" size="0.065"/>

              <body name="link5" pos="0 0 0.1845" gravcomp="1">
                <inertial pos="0 0 0.09" mass="2.6" diaginertia="0.01474 0.01474 0.00936"/>
                <joint name="joint5" axis="0 0 1" range="-2.96705973 2.96705973"/>
                <geom name="link5_geom" fromto="0 0 0 0 0 0.2155" size="0.06"/>

                <body name="link6" pos="0 0 0.2155" gravcomp="1">
                  <inertial pos="0 0 0.03" mass="2.6" diaginertia="0.006102 0.006102 0.00936"/>
                  <joint name="joint6" axis="0 1 0" range="-2.0943951 2.0943951"/>
                  <geom name="link6_geom" fromto="0 0 0 0 0 0.04" size="0.06"/>

                  <body name="link7" pos="0 0 0.081" gravcomp="1">
                    <inertial pos="0 0 0.02" mass="0.9" diaginertia="0.001063 0.001063 0.001822"/>
                    <joint name="joint7" axis="0 0 1" range="-3.05432619 3.05432619"/>
                    <geom name="link7_geom" class="iiwa_grey" type="cylinder" fromto="0 0 0 0 0 0.045"
                          size="0.045"/>
                    <site name="flange" pos="0 0 0.045"/>

                    <body name="hand" pos="0 0 0.045" childclass="gripper" gravcomp="1">
                      <inertial pos="0 0 0.035" mass="0.8" diaginertia="0.001547 0.0004067 0.001473"/>
                      <geom name="hand_adapter" type="cylinder" fromto="0 0 0 0 0 0.02" size="0.04"/>
                      <geom name="palm" pos="0 0 0.04" size="0.025 0.07 0.02"/>
                      <site name="tcp" pos="0 0 0.107" group="4"/>

                      <body name="left_finger" pos="0 0 0.06" gravcomp="1">
                        <inertial pos="0 0.009 0.032" mass="0.1" diaginertia="3.12e-05 3.33e-05 4.53e-06"/>
                        <joint name="left_finger_joint" class="finger" axis="0 1 0"/>
                        <geom name="left_finger_geom" pos="0 0.009 0.032" size="0.01 0.004 0.03"/>
                        <geom name="left_pad" class="pad" pos="0 0.003 0.047" size="0.01 0.002 0.015"/>
                      </body>

                      <body name="right_finger" pos="0 0 0.06" gravcomp="1">
                        <inertial pos="0 -0.009 0.032" mass="0.1" diaginertia="3.12e-05 3.33e-05 4.53e-06"/>
                        <joint name="right_finger_joint" class="finger" axis="0 -1 0"/>
                        <geom name="right_finger_geom" pos="0 -0.009 0.032" size="0.01 0.004 0.03"/>
                        <geom name="right_pad" class="pad" pos="0 -0.003 0.047" size="0.01 0.002 0.015"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Gains: about 45 rad/s, critically damped, for the joint inertias at home (armature in). -->
    <position name="actuator1" class="iiwa" joint="joint1" kp="5000" kv="220" ctrlrange="-2.96705973 2.96705973"
              forcerange="-320 320"/>
    <position name="actuator2" class="iiwa" joint="joint2" kp="7000" kv="300" ctrlrange="-2.0943951 2.0943951"
              forcerange="-320 320"/>
    <position name="actuator3" class="iiwa" joint="joint3" kp="2500" kv="110" ctrlrange="-2.96705973 2.96705973"
              forcerange="-176 176"/>
    <position name="actuator4" class="iiwa" joint="joint4" kp="2500" kv="110" ctrlrange="-2.0943951 2.0943951"
              forcerange="-176 176"/>
    <position name="actuator5" class="iiwa" joint="joint5" kp="300" kv="15" ctrlrange="-2.96705973 2.96705973"
              forcerange="-110 110"/>
    <position name="actuator6" class="iiwa" joint="joint6" kp="300" kv="15" ctrlrange="-2.0943951 2.0943951"
              forcerange="-40 40"/>
    <position name="actuator7" class="iiwa" joint="joint7" kp="200" kv="10" ctrlrange="-3.05432619 3.05432619"
              forcerange="-40 40"/>
    <position name="left_finger_actuator" class="finger" joint="left_finger_joint"/>
    <position name="right_finger_actuator" class="finger" joint="right_finger_joint"/>
  </actuator>
</mujoco>
