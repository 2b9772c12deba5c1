# VINS-RGBD-style baseline: the front camera seen as a D455-class RGB-D pinhole camera (central
# 90 degrees), its depth from the sensor: on simulated data the exact range passed through the
# D455 model of sim/depth_sensor.h (0.6-6 m, sigma = 0.005 r^2, 2 % dropped pixels).
name: front_pinhole_depth
cameras: [0]
frontend:
  detector: shi_tomasi
  max_features: 150
  imu_prediction: false
  ransac: true
  outlier_filter: false
  lens_fov_deg: 90
estimator:
  window: 10
  sfm_cameras: [0]
  sigma_px: 1.0
  use_depth: true
  depth_delta: 6.0       # the sensor's range
  depth_sigma_rel: 0.03  # about its error at 3-6 m
depth:
  source: sensor
  sensor_noise: d455
