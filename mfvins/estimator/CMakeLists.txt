# The sliding-window estimator (its factors first).
add_library(mfvins_estimator estimator.cc reprojection_factor.cc visual_inertial_alignment.cc marginalization.cc
                             structure_from_motion.cc)
target_link_libraries(mfvins_estimator PUBLIC mfvins_imu mfvins_frontend Ceres::ceres PRIVATE opengv)
