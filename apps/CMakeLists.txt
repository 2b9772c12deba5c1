add_executable(mfvins mfvins_main.cc calib_command.cc render_command.cc sim_command.cc track_command.cc eval_command.cc
                      frontend_run.cc bench_command.cc bench_executor.cc vio_run.cc run_command.cc
                      vocab_command.cc depth_command.cc stop_signals.cc)
target_link_libraries(mfvins PRIVATE mfvins_io mfvins_eval mfvins_frontend mfvins_system mfvins_loop mfvins_depth mfvins_sim mfvins_renderer opencv_imgcodecs yaml-cpp CLI11::CLI11)
