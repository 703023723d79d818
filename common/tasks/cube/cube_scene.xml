<!--
  Cube task scene (written for prism from primitives; modelled on OGBench cube-single).

  Frames: the world frame is the robot frame. The arm base sits at the origin on the
  table top (z = 0); +x points away from the robot over the table. The end-effector
  workspace box x in [0.25, 0.6], y in [-0.35, 0.35], z in [0.02, 0.35] lies over the table.

  Arm: five revolute joints (base yaw, shoulder / elbow / wrist pitch, tool roll) and a
  two-finger parallel gripper on two slide joints. Five joints are exactly what a
  top-down grasp needs (position, yaw, and the tool kept vertical); the three pitch
  axes are parallel, so the tool can never tilt sideways. The arm links are visual only
  (no collisions); the palm and the finger pads collide with the cube and the table.

  The code (cube_model.cc) looks joints, actuators, the "ee" site, the "cube" body and
  the "front" camera up by name, and cancels gravity and Coriolis forces on the arm's
  degrees of freedom each physics step (MuJoCo 2.2 has no gravcomp attribute), so the
  position actuators track without a steady-state sag.
-->
<mujoco model="prism_cube">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="10"/>

  <visual>
    <!-- The largest frame Render() accepts. -->
    <global offwidth="512" offheight="512"/>
    <quality offsamples="4" shadowsize="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
  </visual>

  <asset>
    <texture name="wood" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.62 0.55 0.46" rgb2="0.58 0.51 0.42"/>
    <material name="table" texture="wood" texrepeat="6 6" reflectance="0"/>
    <material name="floor" rgba="0.30 0.32 0.35 1" reflectance="0"/>
    <material name="wall" rgba="0.55 0.58 0.62 1" reflectance="0"/>
    <material name="leg" rgba="0.25 0.22 0.20 1"/>
    <material name="arm" rgba="0.82 0.84 0.86 1" specular="0.3"/>
    <material name="joint" rgba="0.20 0.22 0.26 1" specular="0.3"/>
    <material name="finger" rgba="0.15 0.15 0.17 1"/>
    <material name="cube" rgba="0.85 0.18 0.15 1" specular="0.2"/>
  </asset>

  <default>
    <!-- Visual-only geometry unless a class below says otherwise. -->
    <geom contype="0" conaffinity="0" condim="3" friction="1 0.005 0.0001"/>
    <joint type="hinge" limited="true"/>
    <position ctrllimited="true"/>
    <default class="collide">
      <geom contype="1" conaffinity="1" condim="4" friction="1 0.01 0.001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    </default>
    <default class="pad">
      <!-- High friction and torsional friction so a squeezed cube neither slips nor spins. -->
      <geom contype="1" conaffinity="1" condim="4" friction="1.5 0.02 0.002" solref="0.01 1" solimp="0.95 0.99 0.001" material="finger"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.8 0.6 1.6" dir="-0.4 -0.3 -1" directional="true"
           diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1" castshadow="false"/>
    <camera name="front" pos="1.3 0.55 0.8" fovy="45"
            xyaxes="-0.5050 0.8631 0 -0.4571 -0.2675 0.8482"/>

    <!-- Large grid spacing (third size): MuJoCo draws planes as grids of that spacing. -->
    <geom name="floor" type="plane" pos="0 0 -0.75" size="4 4 2" material="floor"/>
    <geom name="wall" type="plane" pos="-0.9 0 0" zaxis="1 0 0" size="4 4 2" material="wall"/>
    <geom name="table" class="collide" type="box" pos="0.35 0 -0.02" size="0.5 0.6 0.02"
          material="table"/>
    <geom type="box" pos="0.78 0.53 -0.385" size="0.03 0.03 0.345" material="leg"/>
    <geom type="box" pos="0.78 -0.53 -0.385" size="0.03 0.03 0.345" material="leg"/>
    <geom type="box" pos="-0.08 0.53 -0.385" size="0.03 0.03 0.345" material="leg"/>
    <geom type="box" pos="-0.08 -0.53 -0.385" size="0.03 0.03 0.345" material="leg"/>

    <body name="base" pos="0 0 0">
      <geom type="cylinder" pos="0 0 0.02" size="0.075 0.02" material="joint"/>
      <body name="turret" pos="0 0 0.04">
        <joint name="base_yaw" axis="0 0 1" range="-2.0 2.0" armature="0.1" damping="80"/>
        <geom type="cylinder" pos="0 0 0.07" size="0.05 0.07" material="arm" mass="1.0"/>
        <body name="upper_arm" pos="0 0 0.16">
          <joint name="shoulder" axis="0 1 0" range="-1.0 1.6" armature="0.1" damping="80"/>
          <geom type="cylinder" size="0.045 0.045" zaxis="0 1 0" material="joint" mass="0.2"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.45" size="0.032" material="arm" mass="0.8"/>
          <body name="forearm" pos="0 0 0.45">
            <!-- The lower limit keeps the elbow up: IK never folds through the straight arm. -->
            <joint name="elbow" axis="0 1 0" range="0.2 2.9" armature="0.1" damping="60"/>
            <geom type="cylinder" size="0.04 0.04" zaxis="0 1 0" material="joint" mass="0.15"/>
            <geom type="capsule" fromto="0 0 0 0 0 0.45" size="0.027" material="arm" mass="0.6"/>
            <body name="wrist" pos="0 0 0.45">
              <joint name="wrist_pitch" axis="0 1 0" range="-1.0 2.6" armature="0.05" damping="20"/>
              <geom type="cylinder" size="0.032 0.032" zaxis="0 1 0" material="joint" mass="0.1"/>
              <geom type="capsule" fromto="0 0 0 0 0 0.06" size="0.024" material="arm" mass="0.2"/>
              <body name="hand" pos="0 0 0.06">
                <joint name="tool_roll" axis="0 0 1" range="-2.9 2.9" armature="0.05" damping="10"/>
                <geom name="palm" class="collide" type="box" pos="0 0 0.015"
                      size="0.022 0.058 0.015" material="joint" mass="0.3"/>
                <!-- The end-effector point: centred between the finger pads. Group 4 is
                     hidden in the task's renders (MuJoCo shows site groups 0-2 by default). -->
                <site name="ee" pos="0 0 0.1" size="0.006" group="4" rgba="0.1 0.8 0.2 1"/>
                <body name="finger_left">
                  <joint name="finger_left" type="slide" axis="0 1 0" range="0 0.04"
                         armature="0.02" damping="15"/>
                  <geom type="box" pos="0 0.006 0.046" size="0.008 0.005 0.016" material="finger"
                        mass="0.02"/>
                  <geom name="pad_left" class="pad" type="box" pos="0 0.006 0.087"
                        size="0.01 0.005 0.025" mass="0.03"/>
                </body>
                <body name="finger_right">
                  <joint name="finger_right" type="slide" axis="0 -1 0" range="0 0.04"
                         armature="0.02" damping="15"/>
                  <geom type="box" pos="0 -0.006 0.046" size="0.008 0.005 0.016" material="finger"
                        mass="0.02"/>
                  <geom name="pad_right" class="pad" type="box" pos="0 -0.006 0.087"
                        size="0.01 0.005 0.025" mass="0.03"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="cube" pos="0.42 0 0.02">
      <freejoint name="cube"/>
      <geom name="cube" class="collide" type="box" size="0.02 0.02 0.02" material="cube"
            mass="0.06"/>
    </body>
  </worldbody>

  <contact>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>

  <actuator>
    <position name="base_yaw" joint="base_yaw" kp="2000" ctrlrange="-2.0 2.0"/>
    <position name="shoulder" joint="shoulder" kp="2000" ctrlrange="-1.0 1.6"/>
    <position name="elbow" joint="elbow" kp="1500" ctrlrange="0.2 2.9"/>
    <position name="wrist_pitch" joint="wrist_pitch" kp="500" ctrlrange="-1.0 2.6"/>
    <position name="tool_roll" joint="tool_roll" kp="300" ctrlrange="-2.9 2.9"/>
    <position name="finger_left" joint="finger_left" kp="300" ctrlrange="0 0.04"/>
    <position name="finger_right" joint="finger_right" kp="300" ctrlrange="0 0.04"/>
  </actuator>
</mujoco>
