# MFVINS, omnidirectional: all four 183-degree fisheye cameras (the paper's main row).
name: omni
cameras: [0, 1, 2, 3]   # front, rear, left, right (config/camchain-imucam.yaml)
frontend:
  detector: grid_fast
  max_features: 60      # per camera (240 in all; the front-only rows keep 150)
  imu_prediction: true
  ransac: true
  outlier_filter: true  # the normalized-plane filter, ||p_n|| > tau removed
  tau: 6.0
  # Each track refined against the image it was born in, so its error does not accumulate
  # (docs/results.md, "Why more features made the estimate worse"): the ATE median over noise
  # seeds 0-2 falls on each of the five DRIVING smoke scenarios.
  reference_refine: translation
estimator:
  window: 10
  sfm_cameras: [0, 2, 1, 3]
  sigma_px: 1.0
  # A track whose newest observation lands more than one sigma (1 px) from its solved
  # landmark has begun to slide off it: it ends there (as omni_overlap). The ATE median over
  # noise seeds 0-2 falls on each of the five DRIVING smoke scenarios (docs/results.md,
  # "omni ends sliding tracks too"); no track ends while an IMU gap is bridged in the window.
  slide_px: 1.0
  max_iterations: 5
  use_depth: false
