# Simulator: world, trajectories, IMU, LiDAR, scenarios and EuRoC export.
# May use mfvins camera models and geometry; never the estimator.
