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
  ate_off: [0.5607, 0.9846, 0.5724]
  ate_on: [0.4862, 0.9228, 0.5479]
table2_localization:
  lengths_m: {driving_case1: 136.391, driving_case2: 295.630, driving_case3: 232.400, driving_case4: 196.798,
              driving_case5: 345.779, driving_mean: 241.400, occlusion_case1: 192.586, occlusion_case2: 132.192,
              occlusion_mean: 162.389}
  columns: [driving_case1, driving_case2, driving_case3, driving_case4, driving_case5, driving_mean,
            occlusion_case1, occlusion_case2, occlusion_mean]
  rows:
    - {method: VINS-MONO, config: front_pinhole, ate: [1.0525, 1.4983, 0.9452, 2.1965, 1.2426, 1.3870, 1.9443, 1.5391, 1.7417]}
    - {method: VINS-MONO, config: front, ate: [1.3605, 1.1905, 4.3665, 2.5488, 3.1643, 2.5261, 4.9033, 3.7529, 4.3281]}
    - {method: MCVIO, config: front_rear, ate: [1.8731, 2.4889, 1.8822, 3.6962, 1.7403, 2.3361, 2.1654, 1.6217, 1.8936]}
    - {method: MCVIO, config: omni, ate: [1.7298, 3.0179, 1.7746, 4.1562, 2.3962, 2.6149, 2.9693, 1.9459, 2.4576]}
    - {method: MFVINS, config: front_rear, ate: [0.7615, 0.7316, 0.8365, 1.0311, 1.5797, 0.9881, 0.7630, 1.1729, 0.9680]}
    - {method: MFVINS, config: omni, ate: [0.6538, 0.5627, 0.6511, 1.2697, 0.5823, 0.7439, 0.6519, 0.4588, 0.5554]}
    - {method: MFVINS(D), config: front_rear_depth, ate: [0.2243, 0.3419, 0.3552, 0.3579, 0.3523, 0.3263, null, null, null]}
    - {method: MFVINS(D), config: omni_depth, ate: [0.2208, 0.1915, 0.2470, 0.1767, 0.2208, 0.2114, null, null, null]}
table5_outlier_filter:      # omni, before PGO
  columns: [driving_case1, driving_case2, driving_case3, driving_case4, driving_case5, occlusion_case1, occlusion_case2]
  ate_off: [1.1153, 2.4120, 1.7342, 2.5005, 1.8269, 1.7840, 0.9781]
  ate_on: [0.9659, 2.3840, 1.6946, 2.1537, 1.4079, 1.6919, 0.9642]
