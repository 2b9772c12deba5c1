# Front and rear fisheye cameras only (the paper's front/rear row).
name: front_rear
cameras: [0, 1]      # front, rear (config/camchain-imucam.yaml: cam1 looks back, cam2 left)
frontend:
  detector: grid_fast
  max_features: 100
  imu_prediction: true
  ransac: true
  outlier_filter: true
  tau: 6.0
estimator:
  window: 10
  sfm_cameras: [0, 1]
  sigma_px: 1.0
  use_depth: false
