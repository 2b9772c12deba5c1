# The SLAM library. Nothing in here may include or link sim/ or renderer/:
# it must run unchanged on real datasets.
add_subdirectory(geometry)
add_subdirectory(camera)
add_subdirectory(io)
add_subdirectory(frontend)
add_subdirectory(eval)
add_subdirectory(imu)
add_subdirectory(estimator)
add_subdirectory(loop)
add_subdirectory(depth)
add_subdirectory(system)
