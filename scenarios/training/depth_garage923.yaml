name: depth_garage923
description: Depth-network training only, mostly plain walls, a ceiling of 3.3 m (garage seed 923, used by no scored scenario).
world: {seed: 923, length: 64, width: 40, height: 3.3, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.5, plain_wall_fraction: 0.7}
trajectory:
  waypoints: [[56, 3.6], [3.5, 3.6], [3.5, 36.4], [60.5, 36.4], [60.5, 20], [8, 20]]
  seed: 123
