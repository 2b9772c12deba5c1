# Learned fisheye depth (MFVINS(D)). The network needs LibTorch (Debian's libtorch-dev, CPU);
# without it the library still builds and every attempt to load or train a network is a
# one-line error.
find_package(Torch QUIET)
if(Torch_FOUND)
  add_library(mfvins_depth depth_common.cc depth_network.cc learned_depth.cc)
  target_link_libraries(mfvins_depth PUBLIC mfvins_io opencv_core PRIVATE opencv_imgproc ${TORCH_LIBRARIES})
  target_compile_definitions(mfvins_depth PUBLIC MFVINS_HAVE_TORCH=1)
  message(STATUS "MFVINS: learned depth with LibTorch ${Torch_VERSION}")
else()
  add_library(mfvins_depth depth_common.cc depth_network_stub.cc learned_depth.cc)
  target_link_libraries(mfvins_depth PUBLIC mfvins_io opencv_core PRIVATE opencv_imgproc)
  message(WARNING "MFVINS: LibTorch not found (apt-get install libtorch-dev): learned depth disabled")
endif()
