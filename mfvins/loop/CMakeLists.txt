# Loop closure: BRIEF, the bag of binary words, the 4-DoF pose graph and relocalization.
add_library(mfvins_loop brief.cc vocabulary.cc pose_graph.cc loop_closure.cc)
target_link_libraries(mfvins_loop PUBLIC mfvins_estimator mfvins_eval mfvins_frontend Ceres::ceres
                                  PRIVATE opengv Threads::Threads)
