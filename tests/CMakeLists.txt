find_package(GTest REQUIRED)
include(GoogleTest)

add_library(lscal_test_support STATIC support/test_support.cc)
target_include_directories(lscal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lscal_test_support PUBLIC lscal::calib GTest::gtest PRIVATE lscal::compile_options)

add_executable(lscal_calib_tests
  calib/camera_model_test.cc
  calib/pattern_test.cc
  calib/closed_form_test.cc
  calib/refinement_test.cc
  calib/uncertainty_test.cc
  calib/gradient_test.cc
  calib/bad_input_test.cc
  calib/serialization_test.cc
)
target_link_libraries(lscal_calib_tests PRIVATE lscal_test_support GTest::gtest_main lscal::compile_options)
target_compile_definitions(lscal_calib_tests PRIVATE LSCAL_CLI_PATH="$<TARGET_FILE:lscal>"
  LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(lscal_calib_tests lscal)
gtest_discover_tests(lscal_calib_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Sessions, rig files, results, report, guidance and `lscal calibrate` (issue 4).
add_executable(lscal_session_tests
  support/session_support.cc
  calib/session_test.cc
  calib/rig_file_test.cc
  calib/view_rejection_test.cc
  calib/result_io_test.cc
  calib/report_test.cc
  calib/calibrate_command_test.cc
  calib/session_doc_test.cc
)
target_link_libraries(lscal_session_tests PRIVATE lscal_test_support GTest::gtest_main opencv_imgcodecs opencv_imgproc lscal::compile_options)
gtest_discover_tests(lscal_session_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
target_compile_definitions(lscal_session_tests PRIVATE LSCAL_BINARY="$<TARGET_FILE:lscal>" LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(lscal_session_tests lscal)

# Replay sessions (tests/data/sessions/): the generator needs the renderer, the replay test the
# image measurement (both from the pixels work); both switch on once those sources are in the tree.
if(EXISTS ${PROJECT_SOURCE_DIR}/calib/src/render.cc)
  add_executable(lscal_make_replay_sessions support/make_replay_sessions.cc support/replay_sessions.cc support/session_support.cc)
  target_link_libraries(lscal_make_replay_sessions PRIVATE lscal_test_support yaml-cpp lscal::compile_options)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/data/sessions AND EXISTS ${PROJECT_SOURCE_DIR}/calib/src/frame_measurement.cc)
  target_sources(lscal_session_tests PRIVATE calib/replay_test.cc)
  target_link_libraries(lscal_session_tests PRIVATE yaml-cpp)
endif()
