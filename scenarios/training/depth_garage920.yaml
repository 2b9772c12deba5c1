name: depth_garage920
description: Depth-network training only, a dense garage with few plain walls (garage seed 920, used by no scored scenario).
world: {seed: 920, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.85, plain_wall_fraction: 0.15}
trajectory:
  waypoints: [[3.5, 30], [3.5, 36.4], [60.5, 36.4], [60.5, 3.6], [3.5, 3.6], [3.5, 20], [56, 20]]
  seed: 120
