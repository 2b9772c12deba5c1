name: driving_case4
description: The south/central loop driven twice.
world: {seed: 104, length: 64, width: 40, pedestrians: 2, moving_vehicle: true}
trajectory:
  waypoints: [[8, 3.6], [60.5, 3.6], [60.5, 20], [3.5, 20], [3.5, 3.6], [60.5, 3.6], [60.5, 20],
              [3.5, 20], [3.5, 10]]
  length: 196.798
  seed: 14
