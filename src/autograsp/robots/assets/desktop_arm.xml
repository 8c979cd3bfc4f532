<!--
  A 4-DOF desktop arm of seed 003's class (the Dobot Magician: 320 mm reach, 500 g
  payload): base yaw (j1), shoulder (j2: the rear arm, 135 mm), elbow (j3: the forearm,
  147 mm), wrist roll (j4). A parallelogram linkage keeps the end-effector plate level, so
  the tool always points straight down: two passive wrist joints, w2 and w3, turn back by
  what the shoulder and the elbow turn (joint equalities; autograsp's kinematics read them,
  robots/coupling.py). Torque motors drive j1-j4 (geared steppers). Frame: x forward at
  j1 = 0, z up; the flange site's z points down, out of the tool.
-->
<mujoco model="desktop_arm">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="da">
      <joint damping="0.05" armature="0.002" frictionloss="0.0"/>
      <geom contype="2" conaffinity="5" rgba="0.12 0.12 0.14 1" condim="3"/>
      <default class="da_link">
        <geom rgba="0.85 0.85 0.87 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="da">
      <inertial mass="1.6" pos="0 0 0.035" diaginertia="0.004 0.004 0.006"/>
      <!-- The base stands on the table, 1 mm clear of it in the model (it is fixed there). -->
      <geom name="base" type="cylinder" size="0.075 0.0345" pos="0 0 0.0355"/>
      <body name="turret" pos="0 0 0.07">
        <inertial mass="0.55" pos="0 0 0.035" diaginertia="0.0012 0.0012 0.0010"/>
        <joint name="j1" axis="0 0 1" range="-2.36 2.36"/>
        <geom name="turret" type="cylinder" size="0.055 0.03" pos="0 0 0.03"/>
        <body name="rear_arm" pos="0 0 0.068">
          <inertial mass="0.22" pos="0 0 0.0675" diaginertia="0.00036 0.00036 0.00004"/>
          <joint name="j2" axis="0 1 0" range="-0.35 1.48"/>
          <geom name="rear_arm" class="da_link" type="capsule" fromto="0 0 0.02 0 0 0.135" size="0.018"/>
          <body name="forearm" pos="0 0 0.135">
            <inertial mass="0.2" pos="0.0735 0 0" diaginertia="0.00003 0.00038 0.00038"/>
            <joint name="j3" axis="0 1 0" range="-1.5 1.7"/>
            <geom name="forearm" class="da_link" type="capsule" fromto="0.02 0 0 0.147 0 0" size="0.015"/>
            <body name="wrist_a" pos="0.147 0 0">
              <inertial mass="0.01" pos="0 0 0" diaginertia="1e-6 1e-6 1e-6"/>
              <joint name="w2" axis="0 1 0" range="-3.2 3.2" damping="0.0" armature="0.0002"/>
              <body name="wrist_b">
                <inertial mass="0.06" pos="0.03 0 -0.01" diaginertia="3e-5 3e-5 3e-5"/>
                <joint name="w3" axis="0 1 0" range="-3.2 3.2" damping="0.0" armature="0.0002"/>
                <!-- The end-effector bracket, 60 mm forward of the wrist. -->
                <geom name="bracket" type="box" size="0.035 0.02 0.008" pos="0.03 0 -0.005"/>
                <body name="tool" pos="0.06 0 -0.015">
                  <inertial mass="0.04" pos="0 0 -0.01" diaginertia="1e-5 1e-5 1e-5"/>
                  <joint name="j4" axis="0 0 1" range="-2.36 2.36"/>
                  <geom name="servo" type="cylinder" size="0.014 0.01" pos="0 0 -0.01"/>
                  <site name="flange" pos="0 0 -0.02" quat="0 1 0 0" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint name="linkage_shoulder" joint1="w2" joint2="j2" polycoef="0 -1 0 0 0" solref="0.002 1"/>
    <joint name="linkage_elbow" joint1="w3" joint2="j3" polycoef="0 -1 0 0 0" solref="0.002 1"/>
  </equality>
  <actuator>
    <motor name="m1" joint="j1" ctrlrange="-3 3"/>
    <motor name="m2" joint="j2" ctrlrange="-8 8"/>
    <motor name="m3" joint="j3" ctrlrange="-8 8"/>
    <motor name="m4" joint="j4" ctrlrange="-0.6 0.6"/>
  </actuator>
</mujoco>
