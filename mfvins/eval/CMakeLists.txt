add_library(mfvins_eval trajectory_eval.cc)
target_link_libraries(mfvins_eval PUBLIC mfvins_io)
