add_executable(mfvins mfvins_main.cc calib_command.cc)
target_link_libraries(mfvins PRIVATE mfvins_io CLI11::CLI11)
