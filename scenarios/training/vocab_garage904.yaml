name: vocab_garage904
description: Vocabulary training only (garage seed 904, used by no scored scenario).
world: {seed: 904, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.5, plain_wall_fraction: 0.4}
trajectory:
  waypoints: [[56, 20], [3.5, 20], [3.5, 36.4], [60.5, 36.4], [60.5, 3.6], [8, 3.6]]
  seed: 94
