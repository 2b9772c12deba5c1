# VINS-Mono with a pinhole lens (the paper's first row): the front camera, with detection and
# tracking restricted to the central 90 degrees a D455-class pinhole colour camera sees.
name: front_pinhole
cameras: [0]
frontend:
  detector: shi_tomasi
  max_features: 150
  imu_prediction: false
  ransac: true
  outlier_filter: false
  lens_fov_deg: 90
estimator:
  window: 10
  sfm_cameras: [0]
  sigma_px: 1.0
  use_depth: false
