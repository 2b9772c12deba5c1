name: depth_garage918
description: Depth-network training only, a higher ceiling (garage seed 918, used by no scored scenario).
world: {seed: 918, length: 64, width: 40, height: 3.1, pedestrians: 3, moving_vehicle: true, bay_occupancy: 0.55, plain_wall_fraction: 0.25}
trajectory:
  waypoints: [[3.5, 10], [3.5, 36.4], [60.5, 36.4], [60.5, 20], [3.5, 20], [3.5, 3.6], [56, 3.6]]
  seed: 118
