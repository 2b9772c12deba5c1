add_library(mfvins_imu imu_preintegration.cc imu_factor.cc)
target_link_libraries(mfvins_imu PUBLIC mfvins_io Ceres::ceres)
