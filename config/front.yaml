# The front fisheye camera alone: monocular VIO on a 183-degree lens (VINS-Mono, fisheye row).
name: front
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
  use_depth: false
