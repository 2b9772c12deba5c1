add_executable(camera_bench camera_bench.cc)
target_link_libraries(camera_bench PRIVATE mfvins_io benchmark::benchmark)
target_compile_definitions(camera_bench PRIVATE MFVINS_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE mfvins_sim mfvins_renderer opencv_imgcodecs benchmark::benchmark)
target_compile_definitions(render_bench PRIVATE MFVINS_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(frontend_bench frontend_bench.cc)
target_link_libraries(frontend_bench PRIVATE mfvins_frontend mfvins_sim opencv_imgproc benchmark::benchmark)
target_compile_definitions(frontend_bench PRIVATE MFVINS_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
