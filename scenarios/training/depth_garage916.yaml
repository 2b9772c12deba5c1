name: depth_garage916
description: Depth-network test only, held out of training and validation (garage seed 916, used by no scored scenario).
world: {seed: 916, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.65, plain_wall_fraction: 0.35}
trajectory:
  waypoints: [[56, 3.6], [3.5, 3.6], [3.5, 36.4], [60.5, 36.4], [60.5, 20], [8, 20]]
  seed: 116
