add_library(mfvins_geometry so3.cc se3.cc)
target_include_directories(mfvins_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mfvins_geometry PUBLIC Eigen3::Eigen)
