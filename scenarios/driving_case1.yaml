name: driving_case1
description: >
  Loop around the central lane and the north lane with a revisit of the start, the plain
  north wall on one side. Paper length 136.391 m.
world:
  seed: 101
  length: 64
  width: 40
  pedestrians: 2
  moving_vehicle: true
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [8, 36.4], [3.5, 30], [3.5, 22], [12, 20]]
  speed: 1.3
  seed: 11
rig:
  camchain: config/camchain-imucam.yaml
  imu: config/imu.yaml
sensor:
  noise_std_dn: 1.5
  vignetting: 0.2
