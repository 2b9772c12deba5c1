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
  depth_sigma_rel: 0.0    # as the paper: the network initializes a depth, the window refines it
depth:
  source: learned        # the fisheye depth network, models/fisheye_depth.pt
