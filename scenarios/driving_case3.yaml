name: driving_case3
description: >
  The outer loop (south, east, north, west) then across the central lane and down the east
  aisle back onto the south lane where it started.
world: {seed: 103, length: 64, width: 40, pedestrians: 2, moving_vehicle: true}
trajectory:
  waypoints: [[3.5, 8], [3.5, 3.6], [60.5, 3.6], [60.5, 36.4], [3.5, 36.4], [3.5, 20], [60.5, 20],
              [60.5, 3.6], [20, 3.6]]
  length: 232.400
  seed: 13
