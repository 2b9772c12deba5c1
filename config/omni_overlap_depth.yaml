# omni_overlap with the learned depth (the depth issue's omni_overlap_depth): the metric depth
# of the cross-camera landmarks and the network's range for every camera's own tracks, each
# range gated and weighed by the network's uncertainty as in the _depth rows. Against
# omni_overlap it is better on three of the five DRIVING smoke medians and worse on two
# (docs/results.md, "Depth that says how sure it is"), so omni_overlap stays the main row.
name: omni_overlap_depth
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
  use_depth: true
  depth_delta: 20.0
  depth_sigma_rel: 0.0
  depth_max_sigma_rel: 0.1
  depth_sigma_from_source: true
  use_cross_camera: true
  # The first window takes its scale from the two-camera landmarks, not from the accelerations
  # alone, so it no longer needs 2.25 s of driving to tell scale from accelerometer bias
  # (omni's keyframe every 0.25 s): a keyframe every 0.12 s and 0.2 m of travel initialize
  # about 1.35 s after the start (docs/results.md, "Metric scale from the overlaps").
  init_min_keyframe_gap_s: 0.12
  init_keyframe_interval_s: 0.12
  init_min_travel_m: 0.2
depth:
  source: learned        # the fisheye depth network, models/fisheye_depth.pt
