# MFVINS(D), omnidirectional: the four fisheye cameras, each with the learned depth network.
name: omni_depth
cameras: [0, 1, 2, 3]   # front, rear, left, right (config/camchain-imucam.yaml)
frontend:
  detector: grid_fast
  max_features: 60      # per camera (240 in all; the front-only rows keep 150)
  imu_prediction: true
  ransac: true
  outlier_filter: true  # the normalized-plane filter, ||p_n|| > tau removed
  tau: 6.0
  # As omni (config/omni.yaml): this row is omni with the depth source, nothing else changed.
  reference_refine: translation
estimator:
  window: 10
  sfm_cameras: [0, 2, 1, 3]
  sigma_px: 1.0
  robust_loss: cauchy
  init_max_scale_sigma: 0.1
  max_iterations: 5
  use_depth: true
  depth_delta: 20.0      # a range is adopted when 0 < D < delta [m]
  depth_sigma_rel: 0.0
  # The network says how sure it is of each range (its uncertainty output): a range it gives
  # more than 10 % is not adopted, and every adopted one stays in the window as a factor of the
  # network's own sigma, not only as an initialization (the paper's use). On the five DRIVING
  # smoke scenarios the three _depth rows are then below their base rows on 14 of 15 medians
  # and tie on the fifteenth (docs/results.md, "Depth that says how sure it is").
  depth_max_sigma_rel: 0.1
  depth_sigma_from_source: true
depth:
  source: learned        # the fisheye depth network, models/fisheye_depth.pt
