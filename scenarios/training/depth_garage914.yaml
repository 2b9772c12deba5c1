name: depth_garage914
description: Depth-network training only (garage seed 914, used by no scored scenario).
world: {seed: 914, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.5, plain_wall_fraction: 0.6}
trajectory:
  waypoints: [[56, 20], [3.5, 20], [3.5, 3.6], [60.5, 3.6], [60.5, 36.4], [8, 36.4]]
  seed: 114

