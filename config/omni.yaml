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
  # slide_px: 1.0 (as omni_overlap) lowers the ATE medians of all five DRIVING smoke scenarios
  # and of all seven full runs, but stays off here for now: with it, loop closure raises the ATE
  # on loop_smoke (0.218 -> 0.285 m) and the estimator on exact tracks + 0.5 px gets worse with
  # 150 features (docs/results.md, "Ending sliding tracks on omni: measured, not the default").
  max_iterations: 5
  use_depth: false
