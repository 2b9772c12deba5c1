include(GoogleTest)

add_library(mfvins_test_support INTERFACE)
target_include_directories(mfvins_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(mfvins_test_support INTERFACE
  MFVINS_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MFVINS_TEST_SHARED_DIR="${MFVINS_SHARED_DIR}")
target_link_libraries(mfvins_test_support INTERFACE GTest::gtest GTest::gtest_main Eigen3::Eigen)

# mfvins_test(NAME LABEL <unit|integration|accuracy> SOURCES ... LIBS ... [PROPS ...])
function(mfvins_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS;PROPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE mfvins_test_support ${T_LIBS})
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS ${T_LABEL} ${T_PROPS}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

mfvins_test(geometry_test LABEL unit SOURCES geometry_test.cc LIBS mfvins_geometry)
mfvins_test(camera_test LABEL unit SOURCES camera_test.cc LIBS mfvins_io opencv_imgcodecs opencv_core)
mfvins_test(kalibr_yaml_test LABEL unit SOURCES kalibr_yaml_test.cc LIBS mfvins_io)

# Formatting is part of the suite so CI keeps the code in the repository's style.
add_test(NAME clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/ci/lint.sh)
set_tests_properties(clang_format PROPERTIES LABELS lint)

mfvins_test(renderer_test LABEL integration SOURCES renderer_test.cc
            LIBS mfvins_sim mfvins_renderer opencv_features2d opencv_imgproc)
mfvins_test(motion_blur_test LABEL integration SOURCES motion_blur_test.cc
            LIBS mfvins_sim mfvins_renderer opencv_imgproc)
mfvins_test(sim_trajectory_test LABEL unit SOURCES sim_trajectory_test.cc LIBS mfvins_sim)
mfvins_test(noise_seed_test LABEL unit SOURCES noise_seed_test.cc LIBS mfvins_sim mfvins_renderer)
mfvins_test(sim_dataset_test LABEL integration SOURCES sim_dataset_test.cc LIBS mfvins_sim yaml-cpp)
mfvins_test(frontend_test LABEL integration SOURCES frontend_test.cc
            LIBS mfvins_frontend mfvins_sim opencv_imgcodecs opencv_features2d)
mfvins_test(reference_patch_test LABEL unit SOURCES reference_patch_test.cc
  LIBS mfvins_frontend opencv_imgproc opencv_video)
mfvins_test(cross_camera_test LABEL unit SOURCES cross_camera_test.cc
  LIBS mfvins_frontend opencv_imgproc)
mfvins_test(fast9_test LABEL unit SOURCES fast9_test.cc
            LIBS mfvins_frontend opencv_features2d opencv_imgcodecs opencv_imgproc)
mfvins_test(eval_test LABEL unit SOURCES eval_test.cc LIBS mfvins_eval)
mfvins_test(track_accuracy_test LABEL unit SOURCES track_accuracy_test.cc LIBS mfvins_eval)
mfvins_test(imu_preintegration_test LABEL unit SOURCES imu_preintegration_test.cc LIBS mfvins_imu mfvins_sim)
mfvins_test(reprojection_factor_test LABEL unit SOURCES reprojection_factor_test.cc LIBS mfvins_estimator)
mfvins_test(vi_alignment_test LABEL unit SOURCES vi_alignment_test.cc LIBS mfvins_estimator mfvins_sim)
mfvins_test(marginalization_test LABEL unit SOURCES marginalization_test.cc LIBS mfvins_estimator mfvins_sim)
mfvins_test(sfm_test LABEL unit SOURCES sfm_test.cc LIBS mfvins_estimator mfvins_sim)

# COST (seconds measured on a 2-core CI host) makes ctest start the longest tests first, so
# that they do not finish alone at the end of a parallel run.

# The quick paper-table run: it must render its dataset, run the three detectors and write
# the markdown table with a row per detector (speed is reported, never asserted).
add_test(NAME bench_table3_quick
         COMMAND mfvins bench --table 3 --quick --out ${CMAKE_BINARY_DIR}/bench_quick
                 --cache ${CMAKE_BINARY_DIR}/bench_cache --root ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_table3_quick PROPERTIES LABELS integration COST 350
  FIXTURES_REQUIRED smoke_dataset
  PASS_REGULAR_EXPRESSION "\\| VINS-Mono[^\n]*shi_tomasi[^\n]*\n\\| MCVIO[^\n]*harris[^\n]*\n\\| MFVINS[^\n]*grid_fast")
mfvins_test(estimator_test LABEL accuracy SOURCES estimator_test.cc LIBS mfvins_system mfvins_sim)

# The rendered smoke dataset the accuracy tests and the quick bench tables share (30 s of
# driving_case1, four cameras with range images), written into the bench cache.
set(MFVINS_SMOKE_DATASET ${CMAKE_BINARY_DIR}/bench_cache/driving_case1_smoke)
add_test(NAME sim_smoke_dataset
         COMMAND mfvins sim --scenario scenarios/driving_case1_smoke.yaml
                 --out ${MFVINS_SMOKE_DATASET} --no-lidar --quiet
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_smoke_dataset PROPERTIES LABELS accuracy FIXTURES_SETUP smoke_dataset)
# The same 30 s with the noise redrawn (noise seeds 1 and 2: IMU, image noise, vibration,
# walkers' and light phases), with range images (the exact-tracks test lifts with them): the
# accuracy tests judge the median of seeds 0-2.
foreach(seed 1 2)
  add_test(NAME sim_smoke_dataset_noise${seed}
           COMMAND mfvins sim --scenario scenarios/driving_case1_smoke.yaml --noise-seed ${seed}
                   --out ${MFVINS_SMOKE_DATASET}_noise${seed} --atomic --no-lidar --quiet
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sim_smoke_dataset_noise${seed} PROPERTIES LABELS accuracy COST 400
                       FIXTURES_SETUP smoke_seeds FIXTURES_REQUIRED smoke_dataset)
endforeach()
# A run and a bench stopped part-way by SIGINT / SIGTERM keep what they computed.
add_test(NAME interrupt_test
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/interrupt_test.sh $<TARGET_FILE:mfvins>
                 ${PROJECT_SOURCE_DIR} ${MFVINS_SMOKE_DATASET} ${CMAKE_BINARY_DIR}/interrupt)
set_tests_properties(interrupt_test PROPERTIES LABELS integration COST 120
                     FIXTURES_REQUIRED smoke_dataset)
mfvins_test(vio_smoke_test LABEL accuracy SOURCES vio_smoke_test.cc LIBS mfvins_system mfvins_sim
            PROPS FIXTURES_REQUIRED smoke_seeds
                  ENVIRONMENT MFVINS_SMOKE_DATASET=${MFVINS_SMOKE_DATASET})

# The quick table 2: every configuration on the two smoke scenarios, the markdown with a row
# per configuration (figures reported, not asserted: the accuracy tests hold the thresholds).
add_test(NAME bench_table2_quick
         COMMAND mfvins bench --table 2 --quick --out ${CMAKE_BINARY_DIR}/bench_quick
                 --cache ${CMAKE_BINARY_DIR}/bench_cache --root ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_table2_quick PROPERTIES LABELS integration COST 1500
  FIXTURES_REQUIRED smoke_dataset
  PASS_REGULAR_EXPRESSION "\\| front_pinhole[^\n]*\n\\| front [^\n]*\n\\| front_rear [^\n]*\n\\| omni [^\n]*\n\\| front_rear_depth[^\n]*\n\\| omni_depth[^\n]*\n\\| front_pinhole_depth[^\n]*\n\\| omni_overlap")
# A second quick bench into the same folder reads the omni run back instead of running it.
add_test(NAME bench_table2_reuse
         COMMAND mfvins bench --table 2 --quick --reuse --scenarios driving_case1 --configs omni
                 --out ${CMAKE_BINARY_DIR}/bench_quick --cache ${CMAKE_BINARY_DIR}/bench_cache
                 --root ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_table2_reuse PROPERTIES LABELS integration DEPENDS bench_table2_quick
  FIXTURES_REQUIRED smoke_dataset
  PASS_REGULAR_EXPRESSION "driving_case1_smoke omni seed 0: omni: ATE [0-9.]+ m[^\n]*\\(reused: ")
mfvins_test(bench_executor_test LABEL unit SOURCES bench_executor_test.cc ../apps/bench_executor.cc)
mfvins_test(system_config_test LABEL unit SOURCES system_config_test.cc LIBS mfvins_system)
mfvins_test(loop_test LABEL unit SOURCES loop_test.cc LIBS mfvins_loop)

# The loop-closure smoke dataset (loop_smoke: 59 s, images only) and the loop tests on it
# and on the driving smoke dataset (which has no revisit).
set(MFVINS_LOOP_DATASET ${CMAKE_BINARY_DIR}/bench_cache/loop_smoke)
add_test(NAME sim_loop_dataset
         COMMAND mfvins sim --scenario scenarios/loop_smoke.yaml --out ${MFVINS_LOOP_DATASET}
                 --no-depth --no-lidar --quiet
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_loop_dataset PROPERTIES LABELS accuracy COST 600 FIXTURES_SETUP loop_dataset
                     FIXTURES_REQUIRED smoke_dataset)
# One fixture and one variable each (gtest_discover_tests flattens lists in PROPERTIES): the
# loop fixture's setup requires the smoke fixture, and both datasets live in the bench cache.
mfvins_test(loop_smoke_test LABEL accuracy SOURCES loop_smoke_test.cc LIBS mfvins_system
            PROPS FIXTURES_REQUIRED loop_dataset
                  ENVIRONMENT MFVINS_BENCH_CACHE=${CMAKE_BINARY_DIR}/bench_cache)
# The fault tests share one fault-free baseline run, so they run as one process.
add_executable(fault_test fault_test.cc)
target_link_libraries(fault_test PRIVATE mfvins_test_support mfvins_system mfvins_sim)
add_test(NAME fault_test COMMAND fault_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(fault_test PROPERTIES LABELS accuracy COST 700 FIXTURES_REQUIRED smoke_dataset
                     ENVIRONMENT MFVINS_SMOKE_DATASET=${MFVINS_SMOKE_DATASET})
mfvins_test(depth_test LABEL unit SOURCES depth_test.cc LIBS mfvins_depth mfvins_system)
mfvins_test(depth_accuracy_test LABEL accuracy SOURCES depth_accuracy_test.cc LIBS mfvins_depth mfvins_sim)

# The bench's Slurm executor against a one-node Slurm brought up on this machine
# (ci/slurm_local.sh, as root): the same table as the local executor, cell for cell; failed
# tasks named; bad Slurm input as one line; a bench stopped by SIGTERM keeps its finished tasks
# and leaves nothing in the queue. It fails, never skips, when Slurm cannot start.
add_test(NAME cluster_bench
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cluster_test.sh $<TARGET_FILE:mfvins>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/cluster)
set_tests_properties(cluster_bench PROPERTIES LABELS cluster COST 300)
