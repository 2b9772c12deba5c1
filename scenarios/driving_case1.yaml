name: driving_case1
description: >
  One loop: central lane east, north lane west along the plain (textureless) north wall,
  then down the west aisle. The paper's 136.4 m ends the drive on the west aisle, before it
  reaches the central lane again, so nothing is revisited in the same direction (by the
  ground truth, no two poses 20 s apart lie within 1 m and 10 deg).
world: {seed: 101, length: 64, width: 40, pedestrians: 2, moving_vehicle: true}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [3.5, 36.4], [3.5, 20], [30, 20]]
  length: 136.391
  seed: 11
