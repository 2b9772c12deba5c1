name: rotational_triangle
description: >
  A triangle with turns in place at every corner (120-150 deg each, 1.5 rad/s peak), the first after 12 m, crossing the empty
  parking rows between pillars.
world: {seed: 121, length: 64, width: 40, pedestrians: 1, moving_vehicle: false, bay_occupancy: 0.0}
# Turns in place at 1.5 rad/s smear about 3 px over a 10 ms shutter (a dim garage's exposure):
# the images are integrated over it (sim/scenario.h, SensorSettings::exposure_ms).
sensor: {exposure_ms: 10}
trajectory:
  waypoints: [[46, 3.6], [58, 3.6], [31, 20], [5, 3.6], [58, 3.6], [31, 20], [5, 3.6]]
  stops: [1, 2, 3, 4, 5]
  turn_rate: 1.5
  length: 119.51
  seed: 31
