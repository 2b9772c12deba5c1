# Published figures of the MFVINS paper (MFVINS-paper.tex, Tables 2-5), transcribed so the
# bench can print them beside ours. Real data: underground parking lot, Jetson AGX Xavier.
table3_feature_detection:   # DRIVING case 1
  - {method: VINS-Mono, detector: shi_tomasi, device: CPU, ms_per_camera: 9.83, untracked: 5254, untracked_pct: 35.05}
  - {method: MCVIO, detector: harris, device: GPU (VPI), ms_per_camera: 0.35, untracked: 97322, untracked_pct: 97.39}
  - {method: MFVINS, detector: grid_fast, device: CPU, ms_per_camera: 0.37, untracked: 3520, untracked_pct: 32.58}
table4_imu_aided_tracker:   # ROTATIONAL, omni, before PGO
  scenarios: [rotational_triangle, rotational_square, rotational_infinite]
  avg_tracked_frames_off: [16.3122, 18.7986, 17.3838]
  avg_tracked_frames_on: [16.3383, 18.8622, 17.7092]
