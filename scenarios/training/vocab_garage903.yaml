name: vocab_garage903
description: Vocabulary training only (garage seed 903, used by no scored scenario).
world: {seed: 903, length: 64, width: 40, pedestrians: 1, moving_vehicle: true, bay_occupancy: 0.3, plain_wall_fraction: 0.2}
trajectory:
  waypoints: [[8, 36.4], [60.5, 36.4], [60.5, 3.6], [3.5, 3.6], [3.5, 20], [56, 20]]
  seed: 93
