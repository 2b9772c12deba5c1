name: vocab_garage901
description: Vocabulary training only (garage seed 901, used by no scored scenario).
world: {seed: 901, length: 64, width: 40, pedestrians: 2, moving_vehicle: true, bay_occupancy: 0.6, plain_wall_fraction: 0.35}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [3.5, 36.4], [3.5, 3.6], [60.5, 3.6]]
  seed: 91
