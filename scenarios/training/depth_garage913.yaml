name: depth_garage913
description: Depth-network training only, a person walking ahead (garage seed 913, used by no scored scenario).
world: {seed: 913, length: 64, width: 40, pedestrians: 1, moving_vehicle: true, bay_occupancy: 0.9, plain_wall_fraction: 0.2}
trajectory:
  waypoints: [[8, 3.6], [60.5, 3.6], [60.5, 20], [3.5, 20], [3.5, 36.4], [56, 36.4]]
  seed: 113
occluder: {distance: 1.5, lateral: 0.3}
