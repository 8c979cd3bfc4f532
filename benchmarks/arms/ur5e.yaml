# Universal Robots UR5e (6-DOF), robosuite's MJCF: run ./get_robosuite_arms.sh first.
# Joint speed limits: UR's 180 deg/s on every joint; home tucked to the +y side, out of
# the head camera's view of the table.
robot:
  hand: three_finger
  external_arm:
    mjcf: robosuite/ur5e/robot.xml
    joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    actuators: [torq_j1, torq_j2, torq_j3, torq_j4, torq_j5, torq_j6]
    mount_body: right_hand
    home: [1.57, -1.9, 2.4, -2.1, -1.57, 0.0]
    max_velocity: 3.14
    max_acceleration: 10.0
