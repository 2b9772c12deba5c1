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
  # A Cauchy loss on the visual factors (VINS-Mono's; Huber before): a track that slides off
  # its landmark (most old tracks are outline corners that do, docs/results.md "The long tracks
  # are mostly outline corners") stops pulling the window. ATE medians of noise seeds 0-2 fall
  # on all five DRIVING smoke scenarios, by 14-55 %.
  robust_loss: cauchy
  # Initialization waits while the visual-inertial alignment's scale is more than 10 % uncertain:
  # a start at constant speed leaves it unobservable (loop_smoke: 25.6 %, its first 2 s of
  # poses up to 2 m off, and loops tied to them), docs/results.md "A scale that is not yet
  # observable". The DRIVING smoke starts, out of rest, initialize as before (6.2 % on
  # driving_case1_smoke).
  init_max_scale_sigma: 0.1
  # slide_px: 1.0 (as omni_overlap), with either loss, lowers the sum of the five DRIVING smoke
  # medians, and with the scale wait loop closure lowers loop_smoke's ATE with it too. It stays
  # off: on the truth's tracks plus 0.5 px of white noise a fixed 1 px limit ends good tracks
  # by the hundred (0.361 m against 0.014 m), and the noise-aware form (slide_median_factor: 3)
  # fails the exact-tracks and the saturated-IMU tests (docs/results.md, "Old observations
  # weighed by age, and sliders ended with a noise-aware limit"). Measured against the best
  # static point (slide_reference: best_point) it passes them and lowers all five smoke medians,
  # but doubles the full driving_case1's ATE (its path 5 % too long) and the rotational
  # square's ("The slide test against the best static point").
  max_iterations: 5
  use_depth: false
