name: occlusion_case2
description: The walking occluder again, on the south and central lanes.
world: {seed: 112, length: 64, width: 40, pedestrians: 1, moving_vehicle: false}
trajectory:
  waypoints: [[8, 3.6], [60.5, 3.6], [60.5, 20], [3.5, 20], [3.5, 36.4], [20, 36.4]]
  length: 132.192
  seed: 22
occluder: {distance: 1.0, lateral: 0.0}
