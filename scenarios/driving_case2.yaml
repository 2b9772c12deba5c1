name: driving_case2
description: >
  Central lane, north lane, the west aisle down to the south lane, back up the east aisle
  and along the central lane again: every lane twice in part, several revisits.
world: {seed: 102, length: 64, width: 40, pedestrians: 3, moving_vehicle: true}
trajectory:
  waypoints: [[8, 20], [60.5, 20], [60.5, 36.4], [3.5, 36.4], [3.5, 3.6], [60.5, 3.6], [60.5, 20],
              [3.5, 20], [3.5, 36.4], [30, 36.4]]
  length: 295.630
  seed: 12
