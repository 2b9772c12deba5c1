name: depth_garage919
description: Depth-network test only, held out of training and validation (garage seed 919, used by no scored scenario).
world: {seed: 919, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.45, plain_wall_fraction: 0.5}
trajectory:
  waypoints: [[56, 20], [3.5, 20], [3.5, 36.4], [60.5, 36.4], [60.5, 3.6], [8, 3.6]]
  seed: 119
