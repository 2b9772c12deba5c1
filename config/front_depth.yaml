# The front fisheye camera with a depth source.
name: front_depth
cameras: [0]
frontend:
  detector: grid_fast
  max_features: 150
  imu_prediction: true
  ransac: true
  outlier_filter: true
  tau: 6.0
estimator:
  window: 10
  sfm_cameras: [0]
  sigma_px: 1.0
  use_depth: true
  depth_delta: 20.0
  depth_sigma_rel: 0.0
  # The network says how sure it is of each range (its uncertainty output): a range it gives
  # more than 10 % is not adopted, and every adopted one stays in the window as a factor of the
  # network's own sigma, not only as an initialization (the paper's use). On the five DRIVING
  # smoke scenarios the three _depth rows are then below their base rows on 14 of 15 medians
  # and tie on the fifteenth (docs/results.md, "Depth that says how sure it is").
  depth_max_sigma_rel: 0.1
  depth_sigma_from_source: true
depth:
  source: learned        # the fisheye depth network, models/fisheye_depth.pt
