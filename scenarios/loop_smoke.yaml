name: loop_smoke
description: >
  A short loop for loop-closure tests: a small garage (aisles at x = 3.5 and 20.5), east along
  the central lane, north, west along the north lane, south down the west aisle and east
  along the central lane again past the start, so the front camera revisits its first metres
  in the same direction, and on round the first corner and up the east aisle: a window that
  initializes only once its scale is observable (the first straight is driven at constant
  speed) has keyframes to revisit too.
world: {seed: 131, length: 24, width: 40, pedestrians: 1, moving_vehicle: false}
trajectory:
  waypoints: [[5, 20], [20.5, 20], [20.5, 36.4], [3.5, 36.4], [3.5, 20], [20.5, 20], [20.5, 30]]
  speed: 2.0
  lateral_accel: 1.0
  seed: 41
