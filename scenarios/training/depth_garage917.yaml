name: depth_garage917
description: Depth-network training only, a lower ceiling (garage seed 917, used by no scored scenario).
world: {seed: 917, length: 64, width: 40, height: 2.6, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.8, plain_wall_fraction: 0.4}
trajectory:
  waypoints: [[60.5, 30], [60.5, 36.4], [3.5, 36.4], [3.5, 3.6], [60.5, 3.6], [60.5, 20], [8, 20]]
  seed: 117
