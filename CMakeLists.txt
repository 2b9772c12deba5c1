cmake_minimum_required(VERSION 3.20)
project(mfvins VERSION 0.1.0 LANGUAGES CXX)

# Multiple-fisheye visual-inertial SLAM and its simulation harness.
# Dependency direction (enforced by the targets below):
#   mfvins_geometry <- mfvins_camera <- mfvins_io <- (frontend, imu, estimator, loop)
#   sim, renderer  -> mfvins (camera models and geometry only), never the reverse
#   apps           -> everything

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# Line tables only (-g1) in place of CMake's full -g: backtraces and profiles keep file and
# line, and a clean build takes about a third less time (Eigen's and Ceres' templates make
# full debug information heavy). The generated code is the same either way.
if(CMAKE_CXX_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING
      "Flags of RelWithDebInfo builds" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(MFVINS_BUILD_TESTS "Build the unit and integration tests" ON)
option(MFVINS_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Location of the shared sensor excerpts (EuRoC, TUM VI) that tests read in place.
set(MFVINS_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder holding data/ with the real sensor excerpts")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video features2d calib3d)
find_package(embree 3 REQUIRED)
find_package(opengv REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # PNG chunk CRCs: a broken image is named before decoding
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

add_subdirectory(mfvins)
add_subdirectory(renderer)
add_subdirectory(sim)
add_subdirectory(apps)

if(MFVINS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MFVINS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
