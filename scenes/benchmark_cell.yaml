# Seed 003's benchmarking cell (autograsp.world.scene.benchmark_cell): a 1600 x 210 mm
# conveyor through a table stretched along it, a vision enclosure (460 x 430 x 420 mm, top
# and side cameras) with a through-beam at its entrance, four load cells under the belt,
# and the Panda with the parallel gripper beside the belt's near end. `autograsp bench
# protocol` drops one object at a time on the belt's far end.
seed: 0
table:
  size: [0.61, 1.6]
  center: [0.45, 0.35]
bin: null
conveyor:
  x: 0.5
  y_range: [-0.45, 1.15]
  width: 0.21
  vision_y: 0.55
  robot_y: 0.0
robot:
  hand: parallel
