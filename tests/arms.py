"""Two arms of other makers' kinds as small MJCF written here (no downloads): a 6-DOF arm
with the UR5e's joint layout and link lengths, and a 7-DOF arm with the iiwa's; capsule
links, motor actuators at their makers' torque limits, no wrist sensor (autograsp mounts
one). ``scene_arm(tmp_path, kind)`` writes one and returns its ``ExternalArm``."""

from __future__ import annotations

from pathlib import Path

from autograsp.world.scene import ExternalArm

ARM6 = """
<mujoco model="arm6">
  <compiler angle="radian"/>
  <default>
    <joint damping="0.5" armature="0.05"/>
    <geom type="capsule" rgba="0.6 0.7 0.8 1"/>
  </default>
  <worldbody>
    <body name="base_link">
      <geom type="cylinder" size="0.075 0.04" pos="0 0 0.04"/>
      <body name="shoulder" pos="0 0 0.163">
        <inertial mass="3.7" pos="0 0 0" diaginertia="0.0103 0.0103 0.0067"/>
        <joint name="shoulder_pan" axis="0 0 1" range="-3.14 3.14"/>
        <geom fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
        <body name="upper_arm" pos="0 0.138 0">
          <inertial mass="8.4" pos="0 0 0.2125" diaginertia="0.134 0.134 0.0151"/>
          <joint name="shoulder_lift" axis="0 1 0" range="-3.14 3.14"/>
          <geom fromto="0 0 0.05 0 0 0.425" size="0.05"/>
          <body name="forearm" pos="0 -0.131 0.425">
            <inertial mass="2.3" pos="0 0 0.196" diaginertia="0.0312 0.0312 0.0041"/>
            <joint name="elbow" axis="0 1 0" range="-3.0 3.0"/>
            <geom fromto="0 0 0.05 0 0 0.392" size="0.04"/>
            <body name="wrist1" pos="0 0 0.392">
              <inertial mass="1.2" pos="0 0.127 0" diaginertia="0.0026 0.0026 0.0022"/>
              <joint name="wrist_1" axis="0 1 0" range="-3.14 3.14"/>
              <geom fromto="0 0.02 0 0 0.127 0" size="0.04"/>
              <body name="wrist2" pos="0 0.127 0">
                <inertial mass="1.2" pos="0 0 0.1" diaginertia="0.0026 0.0026 0.0022"/>
                <joint name="wrist_2" axis="0 0 1" range="-3.14 3.14"/>
                <geom fromto="0 0 0.02 0 0 0.1" size="0.04"/>
                <body name="wrist3" pos="0 0 0.1">
                  <inertial mass="0.19" pos="0 0.07 0" diaginertia="0.00013 0.0001 0.0001"/>
                  <joint name="wrist_3" axis="0 1 0" range="-3.14 3.14"/>
                  <geom fromto="0 0.02 0 0 0.08 0" size="0.035"/>
                  <site name="tool0" pos="0 0.1 0" quat="0.7071068 -0.7071068 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_pan" joint="shoulder_pan" ctrlrange="-150 150"/>
    <motor name="m_lift" joint="shoulder_lift" ctrlrange="-150 150"/>
    <motor name="m_elbow" joint="elbow" ctrlrange="-150 150"/>
    <motor name="m_w1" joint="wrist_1" ctrlrange="-28 28"/>
    <motor name="m_w2" joint="wrist_2" ctrlrange="-28 28"/>
    <motor name="m_w3" joint="wrist_3" ctrlrange="-28 28"/>
  </actuator>
</mujoco>
"""

ARM7 = """
<mujoco model="arm7">
  <compiler angle="radian"/>
  <default>
    <joint damping="0.5" armature="0.05"/>
    <geom type="capsule" rgba="0.9 0.5 0.2 1"/>
  </default>
  <worldbody>
    <body name="link0">
      <geom type="cylinder" size="0.08 0.05" pos="0 0 0.05"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial mass="4" pos="0 -0.03 0.12" diaginertia="0.1 0.09 0.02"/>
        <joint name="A1" axis="0 0 1" range="-2.96 2.96"/>
        <geom fromto="0 0 0 0 0 0.2025" size="0.07"/>
        <body name="link2" pos="0 0 0.2025">
          <inertial mass="4" pos="0.0003 0.059 0.042" diaginertia="0.05 0.018 0.044"/>
          <joint name="A2" axis="0 1 0" range="-2.09 2.09"/>
          <geom fromto="0 0 0 0 0 0.2045" size="0.07"/>
          <body name="link3" pos="0 0 0.2045">
            <inertial mass="3" pos="0 0.03 0.13" diaginertia="0.08 0.075 0.01"/>
            <joint name="A3" axis="0 0 1" range="-2.96 2.96"/>
            <geom fromto="0 0 0 0 0 0.2155" size="0.06"/>
            <body name="link4" pos="0 0 0.2155">
              <inertial mass="2.7" pos="0 0.067 0.034" diaginertia="0.03 0.01 0.029"/>
              <joint name="A4" axis="0 -1 0" range="-2.09 2.09"/>
              <geom fromto="0 0 0 0 0 0.1845" size="0.06"/>
              <body name="link5" pos="0 0 0.1845">
                <inertial mass="1.7" pos="0.0001 0.021 0.076" diaginertia="0.02 0.018 0.005"/>
                <joint name="A5" axis="0 0 1" range="-2.96 2.96"/>
                <geom fromto="0 0 0 0 0 0.2155" size="0.05"/>
                <body name="link6" pos="0 0 0.2155">
                  <inertial mass="1.8" pos="0 0.0006 0.0004" diaginertia="0.005 0.0036 0.0047"/>
                  <joint name="A6" axis="0 1 0" range="-2.09 2.09"/>
                  <geom fromto="0 0 -0.03 0 0 0.05" size="0.05"/>
                  <body name="link7" pos="0 0 0.081">
                    <inertial mass="0.3" pos="0 0 0.02" diaginertia="0.001 0.001 0.001"/>
                    <joint name="A7" axis="0 0 1" range="-3.05 3.05"/>
                    <geom fromto="0 0 0 0 0 0.035" size="0.04"/>
                    <site name="flange" pos="0 0 0.045"/>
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
    <motor name="t1" joint="A1" ctrlrange="-320 320"/>
    <motor name="t2" joint="A2" ctrlrange="-320 320"/>
    <motor name="t3" joint="A3" ctrlrange="-176 176"/>
    <motor name="t4" joint="A4" ctrlrange="-176 176"/>
    <motor name="t5" joint="A5" ctrlrange="-110 110"/>
    <motor name="t6" joint="A6" ctrlrange="-40 40"/>
    <motor name="t7" joint="A7" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
"""

# Homes tucked to the +y side, as the Panda's, so that the head camera sees the table.
ARMS = {
    "arm6": (ARM6, ExternalArm(mjcf="arm6.xml", joints=("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2",
                                                         "wrist_3"),
                               actuators=("m_pan", "m_lift", "m_elbow", "m_w1", "m_w2", "m_w3"), mount_site="tool0",
                               home=(1.57, -1.2, 2.3, -2.7, -1.57, 0.0), max_velocity=3.14, max_acceleration=10.0)),
    "arm7": (ARM7, ExternalArm(mjcf="arm7.xml", joints=tuple(f"A{i}" for i in range(1, 8)),
                               actuators=tuple(f"t{i}" for i in range(1, 8)), mount_site="flange",
                               home=(1.57, 0.3, 0.0, 1.9, 0.0, -0.9, 0.0), max_velocity=(1.7, 1.7, 1.7, 2.2, 2.4, 3.1, 3.1),
                               max_acceleration=8.0)),
}


def scene_arm(folder: Path, kind: str) -> ExternalArm:
    """Write arm ``kind`` ("arm6" or "arm7") into ``folder``; its ``ExternalArm``."""
    xml, ext = ARMS[kind]
    (Path(folder) / ext.mjcf).write_text(xml)
    return ext
