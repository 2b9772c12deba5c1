add_library(mfvins_io config_error.cc kalibr_yaml.cc euroc_dataset.cc)
target_link_libraries(mfvins_io PUBLIC mfvins_camera opencv_core PRIVATE yaml-cpp opencv_imgcodecs opencv_imgproc ZLIB::ZLIB)
