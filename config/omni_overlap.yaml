# MFVINS with the overlaps (this project's row, beyond the paper): omni's four 183-degree
# fisheye cameras, and every feature also matched in the neighbouring cameras that see it in
# the same bundle (mfvins/frontend/cross_camera.h), so a landmark seen by two cameras at once
# has metric depth from the extrinsic baseline.
name: omni_overlap
cameras: [0, 1, 2, 3]   # front, rear, left, right (config/camchain-imucam.yaml)
frontend:
  detector: grid_fast
  max_features: 60      # per camera
  imu_prediction: true
  ransac: true
  outlier_filter: true
  tau: 6.0
  reference_refine: translation
  cross_camera:
    enabled: true
estimator:
  window: 10
  sfm_cameras: [0, 2, 1, 3]
  sigma_px: 1.0
  max_iterations: 5
  use_depth: false
  use_cross_camera: true
