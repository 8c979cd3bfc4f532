<!--
  Three-finger hand: two fingers (f1, f2) on one side with a symmetric spread about the
  palm normal (BarrettHand-like), a thumb (f3) opposite them. Each finger has a proximal
  and a distal phalanx, underactuated through one tendon (length = q_prox + q_dist) driven
  by a position servo with a force limit; a spring keeps the distal phalanx straight until
  the proximal one is stopped by contact (Yale Model-O style). The distal pads wrap the
  fingertip: their lower end is 2 mm past the capsule's, so that a fingertip set down on
  the table touches it with the pad (ended 1 mm short of the capsule's end, a pad set
  down reached only the top 1 mm of a 2 mm coin's rim). A torque sensor at each
  knuckle (site x axis = flexion axis) plays the strain gauge. Frame: z is the approach
  direction, y the closing direction (thumb at -y); site "tcp" is the grasp centre.
-->
<mujoco model="three_finger">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="tf">
      <geom contype="2" conaffinity="5" group="0" rgba="0.25 0.25 0.28 1" condim="3"/>
      <joint axis="1 0 0" damping="1.0" armature="0.001"/>
      <default class="tf_link">
        <geom type="capsule" size="0.011"/>
      </default>
      <default class="tf_pad">
        <geom type="box" condim="4" friction="1.2 0.02 0.0001" rgba="0.1 0.1 0.1 1"
              solref="0.01 1" solimp="0.9 0.95 0.001"/>
      </default>
      <default class="tf_prox">
        <joint range="-0.9 1.6"/>
      </default>
      <default class="tf_dist">
        <joint range="0 1.4" stiffness="0.25" springref="0"/>
      </default>
      <default class="tf_spread">
        <joint axis="0 0 1" range="0 1.5708" damping="0.5"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="hand" childclass="tf">
      <inertial mass="0.8" pos="0 0 0.03" diaginertia="0.0012 0.0012 0.0015"/>
      <geom name="palm" type="cylinder" size="0.055 0.022" pos="0 0 0.028"/>
      <site name="tcp" pos="0 0 0.133" size="0.006" rgba="1 0 0 1" group="4"/>
      <camera name="wrist" pos="0.06 0 0.03" xyaxes="0 1 0 0.9659 0 0.2588" fovy="70"/>
      <!-- finger 1 -->
      <body name="f1_base" pos="0.026 0.042 0.05">
        <joint name="f1_spread" class="tf_spread" axis="0 0 -1"/>
        <geom type="cylinder" size="0.012 0.006" rgba="0.3 0.3 0.3 1"/>
        <body name="f1_prox">
          <inertial mass="0.03" pos="0 0 0.025" diaginertia="8e-6 8e-6 2e-6"/>
          <joint name="f1_prox" class="tf_prox"/>
          <site name="f1_knuckle" size="0.004"/>
          <geom name="f1_prox" class="tf_link" fromto="0 0 0 0 0 0.05"/>
          <geom name="f1_prox_pad" class="tf_pad" size="0.009 0.003 0.016" pos="0 -0.009 0.028"/>
          <site name="f1_prox_touch" type="box" size="0.013 0.009 0.031" pos="0 -0.008 0.025" group="5"/>
          <body name="f1_dist" pos="0 0 0.055">
            <inertial mass="0.02" pos="0 0 0.02" diaginertia="4e-6 4e-6 1e-6"/>
            <joint name="f1_dist" class="tf_dist"/>
            <geom name="f1_dist" class="tf_link" fromto="0 0 0 0 0 0.035" size="0.01"/>
            <geom name="f1_tip_pad" class="tf_pad" size="0.009 0.003 0.0155" pos="0 -0.008 0.0315"/>
            <site name="f1_tip_touch" type="box" size="0.013 0.009 0.03" pos="0 -0.008 0.02" group="5"/>
          </body>
        </body>
      </body>
      <!-- finger 2 -->
      <body name="f2_base" pos="-0.026 0.042 0.05">
        <joint name="f2_spread" class="tf_spread" axis="0 0 1"/>
        <geom type="cylinder" size="0.012 0.006" rgba="0.3 0.3 0.3 1"/>
        <body name="f2_prox">
          <inertial mass="0.03" pos="0 0 0.025" diaginertia="8e-6 8e-6 2e-6"/>
          <joint name="f2_prox" class="tf_prox"/>
          <site name="f2_knuckle" size="0.004"/>
          <geom name="f2_prox" class="tf_link" fromto="0 0 0 0 0 0.05"/>
          <geom name="f2_prox_pad" class="tf_pad" size="0.009 0.003 0.016" pos="0 -0.009 0.028"/>
          <site name="f2_prox_touch" type="box" size="0.013 0.009 0.031" pos="0 -0.008 0.025" group="5"/>
          <body name="f2_dist" pos="0 0 0.055">
            <inertial mass="0.02" pos="0 0 0.02" diaginertia="4e-6 4e-6 1e-6"/>
            <joint name="f2_dist" class="tf_dist"/>
            <geom name="f2_dist" class="tf_link" fromto="0 0 0 0 0 0.035" size="0.01"/>
            <geom name="f2_tip_pad" class="tf_pad" size="0.009 0.003 0.0155" pos="0 -0.008 0.0315"/>
            <site name="f2_tip_touch" type="box" size="0.013 0.009 0.03" pos="0 -0.008 0.02" group="5"/>
          </body>
        </body>
      </body>
      <!-- thumb: rotated half a turn about z so that it closes towards +y -->
      <body name="f3_base" pos="0 -0.042 0.05" quat="0 0 0 1">
        <geom type="cylinder" size="0.012 0.006" rgba="0.3 0.3 0.3 1"/>
        <body name="f3_prox">
          <inertial mass="0.03" pos="0 0 0.025" diaginertia="8e-6 8e-6 2e-6"/>
          <joint name="f3_prox" class="tf_prox"/>
          <site name="f3_knuckle" size="0.004"/>
          <geom name="f3_prox" class="tf_link" fromto="0 0 0 0 0 0.05"/>
          <geom name="f3_prox_pad" class="tf_pad" size="0.009 0.003 0.016" pos="0 -0.009 0.028"/>
          <site name="f3_prox_touch" type="box" size="0.013 0.009 0.031" pos="0 -0.008 0.025" group="5"/>
          <body name="f3_dist" pos="0 0 0.055">
            <inertial mass="0.02" pos="0 0 0.02" diaginertia="4e-6 4e-6 1e-6"/>
            <joint name="f3_dist" class="tf_dist"/>
            <geom name="f3_dist" class="tf_link" fromto="0 0 0 0 0 0.035" size="0.01"/>
            <geom name="f3_tip_pad" class="tf_pad" size="0.009 0.003 0.0155" pos="0 -0.008 0.0315"/>
            <site name="f3_tip_touch" type="box" size="0.013 0.009 0.03" pos="0 -0.008 0.02" group="5"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="f1_tendon"><joint joint="f1_prox" coef="1"/><joint joint="f1_dist" coef="1"/></fixed>
    <fixed name="f2_tendon"><joint joint="f2_prox" coef="1"/><joint joint="f2_dist" coef="1"/></fixed>
    <fixed name="f3_tendon"><joint joint="f3_prox" coef="1"/><joint joint="f3_dist" coef="1"/></fixed>
  </tendon>
  <equality>
    <joint joint1="f2_spread" joint2="f1_spread" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="f1" tendon="f1_tendon" kp="8" ctrlrange="-0.9 3.0" forcerange="-1.5 1.5"/>
    <position name="f2" tendon="f2_tendon" kp="8" ctrlrange="-0.9 3.0" forcerange="-1.5 1.5"/>
    <position name="f3" tendon="f3_tendon" kp="8" ctrlrange="-0.9 3.0" forcerange="-1.5 1.5"/>
    <position name="spread" joint="f1_spread" kp="5" ctrlrange="0 1.5708" forcerange="-2 2"/>
  </actuator>
  <sensor>
    <torque name="f1_knuckle" site="f1_knuckle"/>
    <torque name="f2_knuckle" site="f2_knuckle"/>
    <torque name="f3_knuckle" site="f3_knuckle"/>
    <!-- Tactile pads on the inner side of each phalanx: normal force of the contacts there. -->
    <touch name="f1_prox_touch" site="f1_prox_touch"/>
    <touch name="f1_tip_touch" site="f1_tip_touch"/>
    <touch name="f2_prox_touch" site="f2_prox_touch"/>
    <touch name="f2_tip_touch" site="f2_tip_touch"/>
    <touch name="f3_prox_touch" site="f3_prox_touch"/>
    <touch name="f3_tip_touch" site="f3_tip_touch"/>
  </sensor>
</mujoco>
