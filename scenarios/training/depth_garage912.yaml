name: depth_garage912
description: Depth-network training only (garage seed 912, used by no scored scenario).
world: {seed: 912, length: 64, width: 40, pedestrians: 3, moving_vehicle: true, bay_occupancy: 0.4, plain_wall_fraction: 0.5}
trajectory:
  waypoints: [[56, 36.4], [3.5, 36.4], [3.5, 20], [60.5, 20], [60.5, 3.6], [8, 3.6]]
  seed: 112

