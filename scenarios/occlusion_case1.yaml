name: occlusion_case1
description: >
  A person walks 1 m ahead of the robot the whole way, filling much of the front camera's
  central view and moving with it.
world: {seed: 111, length: 64, width: 40, pedestrians: 1, moving_vehicle: true}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [3.5, 36.4], [3.5, 20], [60.5, 20]]
  length: 192.586
  seed: 21
occluder: {distance: 1.0, lateral: 0.0}
