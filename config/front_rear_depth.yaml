# Front and rear fisheye cameras with a per-camera depth source (MFVINS(D)).
name: front_rear_depth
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
  use_depth: true
  depth_delta: 20.0
  depth_sigma_rel: 0.0    # as the paper: the network initializes a depth, the window refines it
depth:
  source: learned        # the fisheye depth network, models/fisheye_depth.pt
