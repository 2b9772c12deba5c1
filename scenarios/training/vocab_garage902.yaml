name: vocab_garage902
description: Vocabulary training only (garage seed 902, used by no scored scenario).
world: {seed: 902, length: 64, width: 40, pedestrians: 3, moving_vehicle: true, bay_occupancy: 0.8, plain_wall_fraction: 0.5}
trajectory:
  waypoints: [[56, 3.6], [3.5, 3.6], [3.5, 20], [60.5, 20], [60.5, 36.4], [8, 36.4]]
  seed: 92
