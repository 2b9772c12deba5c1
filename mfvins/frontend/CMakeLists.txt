find_package(TBB REQUIRED)
add_library(mfvins_frontend fast9.cc feature_detector.cc outlier_filter.cc imu_rotation_predictor.cc
                            feature_tracker.cc frontend_debug.cc reference_patch.cc
                            cross_camera.cc)
target_link_libraries(mfvins_frontend
  PUBLIC mfvins_io opencv_core
  PRIVATE opencv_features2d opencv_imgproc opencv_video opengv TBB::tbb)
