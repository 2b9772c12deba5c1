name: depth_garage911
description: Depth-network training only (garage seed 911, used by no scored scenario).
world: {seed: 911, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.7, plain_wall_fraction: 0.3}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 3.6], [3.5, 3.6], [3.5, 36.4], [56, 36.4]]
  seed: 111

