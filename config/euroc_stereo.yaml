# EuRoC MAV (ASL layout): the two pinhole cameras of the VI-sensor, calibration from the
# dataset's own sensor.yaml files. The cameras are processed as two monocular streams
# (no stereo matching), as MFVINS treats every camera of a rig.
name: euroc_stereo
cameras: [0, 1]
frontend:
  detector: grid_fast
  max_features: 150
  imu_prediction: true
  ransac: true
  outlier_filter: true
  tau: 6.0
  lens_fov_deg: 180
estimator:
  window: 10
  sfm_cameras: [0, 1]
  sigma_px: 1.5
  use_depth: false
  # A MAV often starts standing on the ground: zero-velocity detection initializes it there
  # and holds it still (the rotors shake the images by up to ~0.8 px).
  zero_velocity: true
  zupt_max_px: 1.0
