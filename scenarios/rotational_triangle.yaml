name: rotational_triangle
description: >
  A triangle with turns in place at every corner (about 130 deg each), crossing the empty
  parking rows between pillars.
world: {seed: 121, length: 64, width: 40, pedestrians: 1, moving_vehicle: false, bay_occupancy: 0.0}
trajectory:
  waypoints: [[5, 3.6], [58, 3.6], [31, 20], [5, 3.6], [58, 3.6], [31, 20]]
  stops: [1, 2, 3, 4]
  length: 119.51
  seed: 31
