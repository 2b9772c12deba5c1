# Ouster OS0-32 class LiDAR for depth-training data (DESIGN.md section 2).
# T_b_l: LiDAR in the body (IMU) frame; LiDAR frame x forward, y left, z up.
beams: 32
vertical_fov_deg: 90.0      # beams evenly spaced from -45 to +45 deg
columns: 1024
rate_hz: 10.0
min_range: 0.3              # [m]
max_range: 50.0             # [m]
T_b_l:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.30]
  - [0.0, 0.0, 0.0, 1.0]
