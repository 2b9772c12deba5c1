# MFVINS default rig: four 183 deg fisheye cameras (front, rear, left, right), 640x360 (16:9),
# Kannala-Brandt KB4 ("pinhole" + "equidistant"), Kalibr camchain-imucam format.
# Body (= IMU) frame: x forward, y left, z up. Camera frame: z optical axis, x right, y down.
# T_cam_imu maps IMU-frame points into the camera frame (T_c_b). The lenses sit 0.15 m
# ahead/behind and 0.12 m left/right of the IMU, 0.05 m above it.
# fx = 196.05 puts the 91.5 deg ray on the left/right image border: 183 deg across the width,
# about 103 deg across the height. t_imu = t_cam + timeshift_cam_imu.
cam0:
  T_cam_imu:
    - [0.0, -1.0, 0.0, 0.0]
    - [0.0, 0.0, -1.0, 0.05]
    - [1.0, 0.0, 0.0, -0.15]
    - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [2, 3]
  camera_model: pinhole
  distortion_coeffs: [0.015, -0.004, 0.0006, -0.00004]
  distortion_model: equidistant
  intrinsics: [196.05, 196.05, 319.5, 179.5]
  resolution: [640, 360]
  rostopic: /front/image_raw
  timeshift_cam_imu: 0.003
cam1:
  T_cam_imu:
    - [0.0, 1.0, 0.0, 0.0]
    - [0.0, 0.0, -1.0, 0.05]
    - [-1.0, 0.0, 0.0, -0.15]
    - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [2, 3]
  camera_model: pinhole
  distortion_coeffs: [0.015, -0.004, 0.0006, -0.00004]
  distortion_model: equidistant
  intrinsics: [196.05, 196.05, 319.5, 179.5]
  resolution: [640, 360]
  rostopic: /rear/image_raw
  timeshift_cam_imu: -0.002
cam2:
  T_cam_imu:
    - [1.0, 0.0, 0.0, 0.0]
    - [0.0, 0.0, -1.0, 0.05]
    - [0.0, 1.0, 0.0, -0.12]
    - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0, 1]
  camera_model: pinhole
  distortion_coeffs: [0.015, -0.004, 0.0006, -0.00004]
  distortion_model: equidistant
  intrinsics: [196.05, 196.05, 319.5, 179.5]
  resolution: [640, 360]
  rostopic: /left/image_raw
  timeshift_cam_imu: 0.004
cam3:
  T_cam_imu:
    - [-1.0, 0.0, 0.0, 0.0]
    - [0.0, 0.0, -1.0, 0.05]
    - [0.0, -1.0, 0.0, -0.12]
    - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0, 1]
  camera_model: pinhole
  distortion_coeffs: [0.015, -0.004, 0.0006, -0.00004]
  distortion_model: equidistant
  intrinsics: [196.05, 196.05, 319.5, 179.5]
  resolution: [640, 360]
  rostopic: /right/image_raw
  timeshift_cam_imu: 0.0015
