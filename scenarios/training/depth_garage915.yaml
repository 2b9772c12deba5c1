name: depth_garage915
description: Depth-network validation only (held out of training) (garage seed 915, used by no scored scenario).
world: {seed: 915, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.6, plain_wall_fraction: 0.35}
trajectory:
  waypoints: [[8, 36.4], [60.5, 36.4], [60.5, 20], [3.5, 20], [3.5, 3.6], [56, 3.6]]
  seed: 115

