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
    # Matched only where both rays are within 75 deg of their lens axis: a calibration is
    # least sure at the rim, and a 0.19 m baseline turns a 0.1 px bearing error into 1.3 % of
    # range at 5 m (docs/results.md, "Metric scale from the overlaps").
    max_incidence_deg: 75
estimator:
  window: 10
  sfm_cameras: [0, 2, 1, 3]
  sigma_px: 1.0
  # A track whose newest observation lands more than one sigma (1 px) from its solved
  # landmark has begun to slide off it (a corner on a depth edge, followed by the tracker): it
  # ends there. The ATE median over noise seeds 0-2 falls on each of the five DRIVING smoke
  # scenarios, for 1.0-2.0 px alike (docs/results.md, "Tracks that slide off their landmark").
  slide_px: 1.0
  max_iterations: 5
  use_depth: false
  use_cross_camera: true
  # The first window takes its scale from the two-camera landmarks, not from the accelerations
  # alone, so it no longer needs 2.25 s of driving to tell scale from accelerometer bias
  # (omni's keyframe every 0.25 s): a keyframe every 0.12 s and 0.2 m of travel initialize
  # about 1.35 s after the start (docs/results.md, "Metric scale from the overlaps").
  init_min_keyframe_gap_s: 0.12
  init_keyframe_interval_s: 0.12
  init_min_travel_m: 0.2
