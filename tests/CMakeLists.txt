include(GoogleTest)

# One GoogleTest executable per module (tests/<module>/), sharing a main that seeds RNGs.
add_library(monotag_test_main STATIC test_main.cc)
target_link_libraries(monotag_test_main PUBLIC GTest::gtest GTest::gmock)

function(monotag_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE monotag_test_main ${ARG_LIBS} monotag_warnings)
  # Tests may reach a module's private headers (its src/), nothing else may.
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tracker/src ${PROJECT_SOURCE_DIR}/backend/src
                                                ${PROJECT_SOURCE_DIR}/frontend/src)
  target_compile_definitions(${name} PRIVATE
    MONOTAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MONOTAG_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

monotag_add_test(core_test
  SOURCES core/geometry_test.cc core/camera_test.cc core/trajectory_test.cc core/file_io_test.cc core/map_test.cc core/flat_map_test.cc
    core/atlas_file_test.cc core/prefetch_queue_test.cc
  LIBS monotag::core opencv_core opencv_calib3d)

monotag_add_test(frontend_test
  SOURCES frontend/calibration_io_test.cc frontend/recording_test.cc frontend/marker_config_test.cc
          frontend/marker_admission_test.cc frontend/orb_extractor_test.cc frontend/orb_matcher_test.cc
          frontend/png_gray8_test.cc
  LIBS monotag::frontend monotag::plugins monotag::synth opencv_core opencv_imgcodecs PkgConfig::libdeflate)

monotag_add_test(synth_test
  SOURCES synth/scene_test.cc synth/renderer_exactness_test.cc
  LIBS monotag::synth monotag::frontend opencv_core opencv_aruco)

monotag_add_test(calib_test
  SOURCES calib/camera_calibration_test.cc
  LIBS monotag::calib monotag::core opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)

monotag_add_test(eval_test
  SOURCES eval/evaluate_test.cc
  LIBS monotag::eval)

monotag_add_test(plugins_test
  SOURCES plugins/corner_contract_test.cc plugins/real_data_test.cc
  LIBS monotag::plugins monotag::synth monotag::frontend opencv_core opencv_calib3d)
target_compile_definitions(plugins_test PRIVATE
  MONOTAG_EXAMPLE_PLUGIN="$<TARGET_FILE:monotag_example_detector>"
  MONOTAG_WRONG_ABI_PLUGIN="$<TARGET_FILE:monotag_wrong_abi_detector>")
add_dependencies(plugins_test monotag_example_detector monotag_wrong_abi_detector)

monotag_add_test(backend_test
  SOURCES backend/marker_corner_error_test.cc backend/point_bundle_adjustment_test.cc
    backend/joint_bundle_adjustment_test.cc backend/pose_graph_test.cc
  LIBS monotag::backend Ceres::ceres)

monotag_add_test(e2e_test
  SOURCES e2e/marker_run_test.cc e2e/orb_run_test.cc e2e/full_run_test.cc e2e/cli_test.cc
    e2e/output_safety_test.cc e2e/declared_sides_test.cc e2e/recovery_test.cc e2e/wrist_test.cc
    e2e/calib_constellation_test.cc e2e/print_test.cc e2e/bench_test.cc e2e/atlas_test.cc
    e2e/export_test.cc e2e/replay_test.cc e2e/report_test.cc e2e/batch_test.cc
    e2e/map_merge_test.cc
  LIBS monotag::eval monotag::core opencv_core opencv_videoio)
target_compile_definitions(e2e_test PRIVATE MONOTAG_BINARY="$<TARGET_FILE:monotag>")
add_dependencies(e2e_test monotag)

monotag_add_test(tracker_test
  SOURCES tracker/rigid_group_pose_test.cc tracker/two_view_initializer_test.cc tracker/frame_tracker_test.cc tracker/local_mapping_test.cc tracker/point_fusion_test.cc
    tracker/marker_tracking_test.cc tracker/map_merging_test.cc tracker/place_recognition_test.cc tracker/loop_consistency_test.cc
    tracker/marker_reconstruction_test.cc tracker/interval_closure_test.cc tracker/pose_support_test.cc
    tracker/monocular_tracker_test.cc tracker/marker_side_fit_test.cc
  LIBS monotag::tracker monotag::plugins monotag::synth)

monotag_add_test(faults_test
  SOURCES faults/reader_fuzz_test.cc
  LIBS monotag::eval monotag::frontend monotag::run opencv_core opencv_imgcodecs)

# Every output file of every mode against docs/schemas (Debian's python3-jsonschema; the
# system interpreter, not one a user put first on PATH).
find_program(MONOTAG_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MONOTAG_SYSTEM_PYTHON)
  message(FATAL_ERROR "/usr/bin/python3 not found: scripts/setup.sh installs python3 and python3-jsonschema")
endif()
add_test(NAME output_schemas
  COMMAND ${MONOTAG_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/schemas/validate_outputs.py
          $<TARGET_FILE:monotag> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/output_schemas)
set_tests_properties(output_schemas PROPERTIES TIMEOUT 600)

# The fault battery (tests/faults/fault_battery.py): bad files, content, configuration and
# calibration, misused outputs, concurrent and interrupted runs, misused evaluation.
add_test(NAME fault_battery
  COMMAND ${MONOTAG_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/faults/fault_battery.py
          $<TARGET_FILE:monotag> ${CMAKE_CURRENT_BINARY_DIR}/fault_battery)
set_tests_properties(fault_battery PROPERTIES TIMEOUT 900 ENVIRONMENT "MONOTAG_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
