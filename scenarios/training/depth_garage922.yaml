name: depth_garage922
description: Depth-network training only, many walkers (garage seed 922, used by no scored scenario).
world: {seed: 922, length: 64, width: 40, pedestrians: 4, moving_vehicle: true, bay_occupancy: 0.6, plain_wall_fraction: 0.3}
trajectory:
  waypoints: [[8, 36.4], [60.5, 36.4], [60.5, 20], [3.5, 20], [3.5, 3.6], [56, 3.6]]
  seed: 122
