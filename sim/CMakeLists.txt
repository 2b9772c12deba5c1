# Simulator: the parking garage world, trajectories, IMU, LiDAR, scenarios, EuRoC export.
# Uses mfvins camera models and geometry and the renderer; never the estimator.
add_library(mfvins_sim procedural_textures.cc parking_garage.cc trajectory.cc scenario.cc faults.cc
                       imu_simulator.cc simulation.cc euroc_writer.cc depth_training.cc depth_sensor.cc)
target_link_libraries(mfvins_sim PUBLIC mfvins_renderer mfvins_io mfvins_depth PRIVATE opencv_imgproc yaml-cpp)
