name: rotational_square
description: A rectangle over the south and central lanes with turns in place at the corners (1.5 rad/s peak), the first after 12 m.
world: {seed: 122, length: 64, width: 40, pedestrians: 1, moving_vehicle: false, bay_occupancy: 0.0}
# Turns in place at 1.5 rad/s smear about 3 px over a 10 ms shutter (a dim garage's exposure):
# the images are integrated over it (sim/scenario.h, SensorSettings::exposure_ms).
sensor: {exposure_ms: 10}
trajectory:
  waypoints: [[46, 3.6], [58, 3.6], [58, 20], [6, 20], [6, 3.6], [58, 3.6], [58, 20], [30, 20]]
  stops: [1, 2, 3, 4, 5, 6]
  turn_rate: 1.5
  length: 139.77
  seed: 32
