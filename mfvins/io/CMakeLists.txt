add_library(mfvins_io config_error.cc kalibr_yaml.cc)
target_link_libraries(mfvins_io PUBLIC mfvins_camera PRIVATE yaml-cpp)
