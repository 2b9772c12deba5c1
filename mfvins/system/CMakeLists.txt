# The whole odometry: configuration files, frontend and estimator driven over a sensor stream.
add_library(mfvins_system system_config.cc vio_system.cc)
target_link_libraries(mfvins_system PUBLIC mfvins_frontend mfvins_estimator mfvins_eval mfvins_loop mfvins_depth
                                    PRIVATE yaml-cpp)
