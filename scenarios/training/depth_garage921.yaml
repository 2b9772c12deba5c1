name: depth_garage921
description: Depth-network training only, a sparse garage, a ceiling of 2.8 m (garage seed 921, used by no scored scenario).
world: {seed: 921, length: 64, width: 40, height: 2.8, pedestrians: 1, moving_vehicle: true, bay_occupancy: 0.3, plain_wall_fraction: 0.45}
trajectory:
  waypoints: [[60.5, 10], [60.5, 3.6], [3.5, 3.6], [3.5, 36.4], [60.5, 36.4], [60.5, 20], [8, 20]]
  seed: 121
