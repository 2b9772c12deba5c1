name: driving_case5
description: The outer loop twice, then into the central lane.
world: {seed: 105, length: 64, width: 40, pedestrians: 3, moving_vehicle: true}
trajectory:
  waypoints: [[8, 3.6], [60.5, 3.6], [60.5, 36.4], [3.5, 36.4], [3.5, 3.6], [60.5, 3.6], [60.5, 36.4],
              [3.5, 36.4], [3.5, 20], [60.5, 20]]
  length: 345.779
  seed: 15
