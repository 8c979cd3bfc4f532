# KUKA LBR iiwa 14 R820 (7-DOF), robosuite's MJCF: run ./get_robosuite_arms.sh first.
# Joint speed limits from KUKA's datasheet (85, 85, 100, 75, 130, 135, 135 deg/s).
# Mounted 10 cm further from the table and 10 cm higher than the Panda: at the Panda's
# mount its joint 4 (120 deg) keeps the tool from pointing down within about 35 cm of the
# base; `autograsp robot check iiwa.yaml --place` found this mount (the whole table in
# reach within the grasps' 35 deg tilt, at the grasp and 15 cm over it).
robot:
  hand: three_finger
  base_pose: [-0.1, 0.0, 0.0]
  mount_height: 0.85
  external_arm:
    mjcf: robosuite/iiwa/robot.xml
    joints: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6, joint_7]
    actuators: [torq_j1, torq_j2, torq_j3, torq_j4, torq_j5, torq_j6, torq_j7]
    mount_body: right_hand
    home: [1.57, 0.3, 0.0, -1.9, 0.0, 0.9, 0.0]
    max_velocity: [1.48, 1.48, 1.74, 1.31, 2.27, 2.36, 2.36]
    max_acceleration: 8.0
