name: driving_case1
description: >
  One loop: central lane east, north lane west along the plain (textureless) north wall,
  back down the west aisle onto the central lane, closing the loop near the start.
world: {seed: 101, length: 64, width: 40, pedestrians: 2, moving_vehicle: true}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [3.5, 36.4], [3.5, 20], [30, 20]]
  length: 136.391
  seed: 11
