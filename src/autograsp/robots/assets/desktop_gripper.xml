<!--
  The desktop arm's 2-finger gripper (seed 003 Table 3: range 0-27.5 mm, at most 8 N,
  500 g payload): two fingers, 0-13.75 mm each, kept symmetric by an equality
  constraint, driven through the fixed tendon "width" by a position servo with an 8 N
  force limit. Frame: z is the approach direction, y the closing direction; site "tcp"
  lies between the pad centres.
-->
<mujoco model="desktop_gripper">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="dg">
      <geom contype="2" conaffinity="5" group="0" rgba="0.2 0.2 0.22 1" condim="3"/>
      <joint damping="4" armature="0.002"/>
      <default class="dg_pad">
        <geom type="box" condim="4" friction="1.2 0.02 0.0001" rgba="0.08 0.08 0.08 1"
              solref="0.01 1" solimp="0.9 0.95 0.001"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="hand" childclass="dg">
      <inertial mass="0.12" pos="0 0 0.02" diaginertia="8e-5 6e-5 4e-5"/>
      <geom name="palm" type="box" size="0.015 0.03 0.015" pos="0 0 0.015"/>
      <site name="tcp" pos="0 0 0.052" size="0.004" rgba="1 0 0 1" group="4"/>
      <camera name="wrist" pos="0.03 0 0.01" xyaxes="0 1 0 0.9659 0 0.2588" fovy="70"/>
      <body name="finger_left" pos="0 0 0.03">
        <inertial mass="0.01" pos="0 0.006 0.012" diaginertia="2e-6 2e-6 1e-6"/>
        <joint name="finger_left" type="slide" axis="0 1 0" range="0 0.01375"/>
        <geom name="finger_left_body" type="box" size="0.006 0.004 0.012" pos="0 0.0085 0.01"/>
        <geom name="pad_left" class="dg_pad" size="0.006 0.0025 0.012" pos="0 0.0025 0.022"/>
      </body>
      <body name="finger_right" pos="0 0 0.03">
        <inertial mass="0.01" pos="0 -0.006 0.012" diaginertia="2e-6 2e-6 1e-6"/>
        <joint name="finger_right" type="slide" axis="0 -1 0" range="0 0.01375"/>
        <geom name="finger_right_body" type="box" size="0.006 0.004 0.012" pos="0 -0.0085 0.01"/>
        <geom name="pad_right" class="dg_pad" size="0.006 0.0025 0.012" pos="0 -0.0025 0.022"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="width">
      <joint joint="finger_left" coef="1"/>
      <joint joint="finger_right" coef="1"/>
    </fixed>
  </tendon>
  <equality>
    <joint joint1="finger_right" joint2="finger_left" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="gripper" tendon="width" kp="800" ctrlrange="0 0.0275" forcerange="-8 8"/>
  </actuator>
</mujoco>
